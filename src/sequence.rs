//! Image sequences: numbered output paths, frame ranges and shards.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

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

/// The frames of `start..end` that shard `i` of `n` renders: every n-th,
/// starting at `start + i`. The n shards together cover each frame once.
pub fn shard_frames((start, end): (u32, u32), (i, n): (u32, u32)) -> impl Iterator<Item = u32> {
    (start..end).filter(move |f| (f - start) % n == i)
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
        all.sort();
        assert_eq!(all, (2..13).collect::<Vec<_>>());
    }
}
