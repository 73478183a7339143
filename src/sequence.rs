//! Image sequences: numbered output paths, frame ranges and shards, and
//! the sequence loop that poses, renders and stores frame after frame in
//! one world (meshes' BLAS built once, unchanged frames reused).

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::color::Look;
use crate::error::{Error, Result};
use crate::image_io::{OutputFormat, refuse_read_only, write_image};
use crate::render::film::Film;
use crate::scene::Scene;
use crate::systems::AccelStats;

/// `out/frame_####.png` with frame 7 -> `out/frame_0007.png`: the last run
/// of `#` in the file name becomes the zero-padded frame number (wider
/// numbers are not cut).
pub fn frame_path(pattern: &Path, frame: u32) -> Result<PathBuf> {
    let name = pattern
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| {
            Error::Settings(format!(
                "output pattern {} has no file name",
                pattern.display()
            ))
        })?;
    let end = name.rfind('#').ok_or_else(|| {
        Error::Settings(format!(
            "output pattern {name} has no #### run for the frame number"
        ))
    })? + 1;
    let start = name[..end].trim_end_matches('#').len();
    let width = end - start;
    let file = format!("{}{frame:0width$}{}", &name[..start], &name[end..]);
    Ok(pattern.with_file_name(file))
}

/// `A..B` (B exclusive, as Rust ranges).
pub fn parse_frames(s: &str) -> Result<(u32, u32)> {
    let bad = || {
        Error::Settings(format!(
            "--frames `{s}`: expected A..B with A < B, e.g. 0..24"
        ))
    };
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let (a, b): (u32, u32) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a >= b {
        return Err(bad());
    }
    Ok((a, b))
}

/// `i/n` with 0 <= i < n.
pub fn parse_shard(s: &str) -> Result<(u32, u32)> {
    let bad = || {
        Error::Settings(format!(
            "--shard `{s}`: expected i/n with 0 <= i < n, e.g. 0/4"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u32, u32) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The environment variable that gives the shard count to a Kubernetes
/// Indexed Job (which sets only the index): set it to the Job's
/// `completions`.
pub const SHARD_COUNT_VAR: &str = "WAVETRACE_SHARD_COUNT";

/// `--shard auto`: shard i of n from the scheduler's environment, read
/// through `var`:
/// - Slurm job arrays: i = (`SLURM_ARRAY_TASK_ID` - `SLURM_ARRAY_TASK_MIN`)
///   / step and n = `SLURM_ARRAY_TASK_COUNT`, or (`_MAX` - `_MIN`) / step
///   + 1, step being `SLURM_ARRAY_TASK_STEP` (default 1);
/// - Kubernetes Indexed Jobs: i = `JOB_COMPLETION_INDEX`, n =
///   [`SHARD_COUNT_VAR`].
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<(u32, u32)> {
    let num = |k: &str| -> Result<Option<u32>> {
        match var(k) {
            None => Ok(None),
            Some(v) => v.trim().parse().map(Some).map_err(|_| {
                Error::Settings(format!("--shard auto: {k}=`{v}` is not a whole number"))
            }),
        }
    };
    let check = |i: u32, n: u32, from: &str| {
        if n == 0 || i >= n {
            Err(Error::Settings(format!(
                "--shard auto: {from} gives shard {i} of {n}, which does not exist"
            )))
        } else {
            Ok((i, n))
        }
    };
    if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
        let n = match (num("SLURM_ARRAY_TASK_COUNT")?, num("SLURM_ARRAY_TASK_MAX")?) {
            (Some(count), _) => count,
            (None, Some(max)) if max >= min => (max - min) / step + 1,
            _ => {
                return Err(Error::Settings(
                    "--shard auto: SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX".into(),
                ));
            }
        };
        let i = id.checked_sub(min).ok_or_else(|| {
            Error::Settings(format!(
                "--shard auto: SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
            ))
        })? / step;
        return check(i, n, "Slurm");
    }
    if let Some(i) = num("JOB_COMPLETION_INDEX")? {
        let n = num(SHARD_COUNT_VAR)?.ok_or_else(|| {
            Error::Settings(format!(
                "--shard auto: JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job) but {SHARD_COUNT_VAR} is not: set it to the Job's completions"
            ))
        })?;
        return check(i, n, "Kubernetes");
    }
    Err(Error::Settings(
        "--shard auto: no scheduler found (neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set); give --shard i/n".into(),
    ))
}

/// How many frames [`shard_frames`] yields, computed without iterating.
pub fn shard_len((start, end): (u32, u32), (i, n): (u32, u32)) -> u64 {
    let span = end.saturating_sub(start) as u64;
    span.saturating_sub(i as u64).div_ceil(n as u64)
}

/// The frames of `start..end` that shard `i` of `n` renders: every n-th,
/// starting at `start + i`. The n shards together cover each frame once.
pub fn shard_frames((start, end): (u32, u32), (i, n): (u32, u32)) -> impl Iterator<Item = u32> {
    (start..end).filter(move |f| (f - start) % n == i)
}

/// Where the frames of a sequence go.
pub trait FrameSink {
    /// Whether `frame` is already stored (resuming): it is skipped. Asked
    /// before the frame is rendered, so an error here (an output that may
    /// not be replaced) stops the sequence before the work.
    fn exists(&mut self, _frame: u32) -> Result<bool> {
        Ok(false)
    }
    /// Stores a finished frame.
    fn store(&mut self, frame: u32, film: &Film) -> Result<()>;
}

/// Frames as numbered image files: `pattern` with its run of `#` replaced
/// by the frame number (see [`frame_path`]).
pub struct ImageFiles<'a> {
    pub pattern: &'a Path,
    pub format: OutputFormat,
    pub look: Look,
    /// Frames whose file exists are skipped.
    pub resume: bool,
    /// Read-only frame files are replaced instead of refused.
    pub replace_read_only: bool,
}

impl FrameSink for ImageFiles<'_> {
    fn exists(&mut self, frame: u32) -> Result<bool> {
        let path = frame_path(self.pattern, frame)?;
        if self.resume && path.exists() {
            return Ok(true);
        }
        if !self.replace_read_only {
            refuse_read_only(&path)?;
        }
        Ok(false)
    }
    fn store(&mut self, frame: u32, film: &Film) -> Result<()> {
        write_image(
            film,
            &frame_path(self.pattern, frame)?,
            self.format,
            self.look,
        )
    }
}

/// What happened to one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    Rendered {
        accel: AccelStats,
        rays: u64,
    },
    /// Nothing moved since the previous frame: its image was stored again.
    Reused,
    /// Already stored; not rendered.
    Skipped,
}

/// One line of a sequence's report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameReport {
    pub frame: u32,
    pub seconds: f64,
    pub outcome: Outcome,
}

impl fmt::Display for FrameReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "frame {:>5}  {:>8.3} s  ", self.frame, self.seconds)?;
        match self.outcome {
            Outcome::Rendered { accel, rays } => write!(
                f,
                "{} BLAS built, TLAS over {} instances: BVH {:.2} ms; {rays} rays",
                accel.blas_builds,
                accel.tlas_instances,
                accel.total_time().as_secs_f64() * 1e3,
            ),
            Outcome::Reused => write!(f, "unchanged: previous frame reused"),
            Outcome::Skipped => write!(f, "exists, skipped (--resume)"),
        }
    }
}

/// Progress callbacks of [`render_sequence`].
pub struct SequenceProgress<'a> {
    /// 1 per finished tile, from the worker threads.
    pub tile: &'a (dyn Fn(u64) + Sync),
    /// After each frame.
    pub frame: &'a (dyn Fn(&FrameReport) + Sync),
}

/// Poses `scene` at each of `frames` in turn and stores its image in
/// `sink`: rendered on the current rayon pool, or the previous frame's
/// image again when nothing moved, or nothing when the sink has it already.
pub fn render_sequence(
    scene: &mut Scene,
    frames: impl IntoIterator<Item = u32>,
    sink: &mut impl FrameSink,
    progress: &SequenceProgress,
) -> Result<Vec<FrameReport>> {
    let mut reports = Vec::new();
    let mut previous: Option<Film> = None;
    for frame in frames {
        let start = Instant::now();
        let changed = crate::pose_frame(scene, frame);
        let outcome = if sink.exists(frame)? {
            previous = None;
            Outcome::Skipped
        } else {
            match (&previous, changed) {
                (Some(film), false) => {
                    sink.store(frame, film)?;
                    Outcome::Reused
                }
                _ => {
                    let rendered = crate::render_scene(scene, progress.tile);
                    sink.store(frame, &rendered.film)?;
                    previous = Some(rendered.film);
                    Outcome::Rendered {
                        accel: rendered.accel,
                        rays: rendered.stats.rays_traced(),
                    }
                }
            }
        };
        let report = FrameReport {
            frame,
            seconds: match outcome {
                Outcome::Skipped => 0.0,
                _ => start.elapsed().as_secs_f64(),
            },
            outcome,
        };
        (progress.frame)(&report);
        reports.push(report);
    }
    Ok(reports)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_paths_pad_the_last_hash_run() {
        let p = |s: &str, f| frame_path(Path::new(s), f).unwrap();
        assert_eq!(
            p("out/frame_####.png", 7),
            PathBuf::from("out/frame_0007.png")
        );
        assert_eq!(p("a#b_##.exr", 123), PathBuf::from("a#b_123.exr"));
        assert_eq!(p("f_#.png", 12345), PathBuf::from("f_12345.png"));
        assert!(frame_path(Path::new("plain.png"), 1).is_err());
    }

    #[test]
    fn ranges_and_shards() {
        assert_eq!(parse_frames("3..10").unwrap(), (3, 10));
        assert!(parse_frames("5..5").is_err() && parse_frames("x").is_err());
        assert_eq!(parse_shard("1/3").unwrap(), (1, 3));
        assert!(parse_shard("3/3").is_err() && parse_shard("0/0").is_err());
        let mut all: Vec<u32> = (0..3).flat_map(|i| shard_frames((2, 13), (i, 3))).collect();
        // --shard auto from schedulers' environments.
        let env = |pairs: &[(&'static str, &'static str)]| {
            let pairs = pairs.to_vec();
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
            ("SLURM_ARRAY_TASK_MAX", "8"),
        ];
        assert_eq!(shard_from_env(env(&slurm)).unwrap(), (2, 4));
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ];
        assert_eq!(shard_from_env(env(&stepped)).unwrap(), (2, 4));
        let counted = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(shard_from_env(env(&counted)).unwrap(), (2, 3));
        let k8s = [
            ("JOB_COMPLETION_INDEX", "1"),
            ("WAVETRACE_SHARD_COUNT", "4"),
        ];
        assert_eq!(shard_from_env(env(&k8s)).unwrap(), (1, 4));
        let no_count = [("JOB_COMPLETION_INDEX", "1")];
        assert!(
            shard_from_env(env(&no_count))
                .unwrap_err()
                .to_string()
                .contains("WAVETRACE_SHARD_COUNT")
        );
        assert!(
            shard_from_env(env(&[]))
                .unwrap_err()
                .to_string()
                .contains("no scheduler")
        );
        let past = [
            ("JOB_COMPLETION_INDEX", "4"),
            ("WAVETRACE_SHARD_COUNT", "4"),
        ];
        assert!(shard_from_env(env(&past)).is_err());
        all.sort();
        assert_eq!(all, (2..13).collect::<Vec<_>>());
        for i in 0..3 {
            assert_eq!(
                shard_len((2, 13), (i, 3)),
                shard_frames((2, 13), (i, 3)).count() as u64
            );
        }
        // Four billion frames are counted, not listed.
        assert_eq!(shard_len((0, u32::MAX), (1, 2)), (u32::MAX as u64) / 2);
    }
}
