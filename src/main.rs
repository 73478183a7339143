//! The `wavetrace` command line: argument parsing, progress and summaries.
//! The work is done by the library.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use wavetrace::image_io::compare::{compare, diff_image};
use wavetrace::image_io::{OutputFormat, check_output, read_image, write_image};
use wavetrace::settings::{Adaptive, BvhQuality};
use wavetrace::{
    Error, Frame, RenderSettings, Scene, load_scene, load_scene_with_animation, render_scene,
    render_scene_reference, sequence, sweep, tile_count,
};

#[derive(Parser)]
#[command(
    name = "wavetrace",
    version,
    about = "A data-oriented Whitted ray tracer"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to an image (.png, .exr or .hdr, by extension).
    Render(RenderArgs),
    /// Render an animated scene (RON or glTF) to numbered images.
    Animate(AnimateArgs),
    /// Compare two images of the same size (EXR, HDR or PNG; PNG is sRGB-decoded).
    Compare(CompareArgs),
    /// Render a scene over a grid of quality knobs and plot time against error.
    Sweep(SweepArgs),
}

/// Settings shared by `render` and `sweep`.
#[derive(clap::Args)]
struct Overrides {
    /// Image width in pixels (overrides the scene).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene).
    #[arg(long)]
    height: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene: a RON file, or a glTF file (.gltf, .glb) rendered on its own.
    scene: PathBuf,
    /// Output image: .png (8-bit sRGB), .exr (linear float), .hdr (RGBE).
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    size: Overrides,
    /// Samples per pixel, a square k*k on a regular sub-pixel grid.
    #[arg(long)]
    spp: Option<u32>,
    /// Deepest reflection/refraction ray traced.
    #[arg(long)]
    max_depth: Option<u32>,
    /// Cull secondary rays whose weight is below this (0 disables culling).
    #[arg(long)]
    min_weight: Option<f32>,
    /// Adaptive anti-aliasing: split squares whose corners differ by more than this.
    #[arg(long)]
    adaptive_threshold: Option<f32>,
    /// Adaptive anti-aliasing: deepest subdivision level.
    #[arg(long)]
    adaptive_level: Option<u32>,
    /// BVH build preset: fastest, very-fast, fast, medium, slow, very-slow.
    #[arg(long, value_parser = parse_quality)]
    bvh_quality: Option<BvhQuality>,
    /// Render the reference: the recursive integrator, 256 spp (or --spp),
    /// max depth 32 (or --max-depth), culling only below 1e-6 of a sample.
    #[arg(long)]
    reference: bool,
    /// Linear exposure scale for PNG output.
    #[arg(long)]
    exposure: Option<f32>,
    /// Write 16-bit PNG instead of 8-bit.
    #[arg(long)]
    png16: bool,
    /// Render the scene posed at this frame of its animation.
    #[arg(long)]
    frame: Option<u32>,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct AnimateArgs {
    /// The scene: RON with an `animation` section, or a glTF file.
    scene: PathBuf,
    /// Output pattern; the run of # is the zero-padded frame number.
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    size: Overrides,
    /// Frames A..B (B exclusive); default: the scene's own range.
    #[arg(long)]
    frames: Option<String>,
    /// Render only shard i of n (every n-th frame from A + i).
    #[arg(long)]
    shard: Option<String>,
    /// Skip frames whose image already exists (complete: files are renamed into place).
    #[arg(long)]
    resume: bool,
    /// The glTF animation to play (default: the first).
    #[arg(long)]
    animation: Option<String>,
    /// Samples per pixel, a square k*k.
    #[arg(long)]
    spp: Option<u32>,
    /// Deepest reflection/refraction ray traced.
    #[arg(long)]
    max_depth: Option<u32>,
    /// Write 16-bit PNG instead of 8-bit.
    #[arg(long)]
    png16: bool,
    /// No progress bars and no summary.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct CompareArgs {
    /// The image under test.
    a: PathBuf,
    /// The reference image.
    b: PathBuf,
    /// Per-pixel tolerance (largest channel difference) for the share of pixels over it.
    #[arg(long, default_value_t = 1.0 / 255.0)]
    tolerance: f64,
    /// Write a false-colour error image with a legend (PNG).
    #[arg(long)]
    diff: Option<PathBuf>,
    /// Exit with status 1 when the RMSE exceeds this.
    #[arg(long)]
    max_rmse: Option<f64>,
}

#[derive(clap::Args)]
struct SweepArgs {
    /// The scene file (RON).
    scene: PathBuf,
    /// Reference image of the scene at the sweep's size (see `render --reference`).
    #[arg(long)]
    reference: PathBuf,
    /// Folder for SCENE.csv and SCENE.svg.
    #[arg(short, long, default_value = ".")]
    out_dir: PathBuf,
    #[command(flatten)]
    size: Overrides,
    /// Renders per setting; the fastest counts.
    #[arg(long, default_value_t = 2)]
    repeats: u32,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_quality(s: &str) -> Result<BvhQuality, String> {
    BvhQuality::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = BvhQuality::ALL.iter().map(|q| q.name()).collect();
        format!("unknown BVH quality `{s}` (one of {})", names.join(", "))
    })
}

/// A command's failure: an error to print, or a verdict (exit 1, already reported).
enum Failure {
    Error(Error),
    Verdict,
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Error(e)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args).map_err(Failure::from),
        Command::Animate(args) => animate(args).map_err(Failure::from),
        Command::Compare(args) => compare_images(args),
        Command::Sweep(args) => run_sweep(args).map_err(Failure::from),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Verdict) => ExitCode::from(1),
        Err(Failure::Error(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Error> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(Error::Settings("--threads must be at least 1".into()));
        }
        pool = pool.num_threads(n);
    }
    pool.build()
        .map_err(|e| Error::Settings(format!("cannot start worker threads: {e}")))
}

fn progress_bar(quiet: bool, len: u64, what: &str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} {what} [{{bar:40}}] {{pos}}/{{len}} {{elapsed}} (eta {{eta}})"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

fn apply_size(scene: &mut Scene, size: &Overrides) {
    let s = &mut scene.settings;
    s.width = size.width.unwrap_or(s.width);
    s.height = size.height.unwrap_or(s.height);
}

fn render(args: RenderArgs) -> Result<(), Error> {
    let start = Instant::now();
    let format = check_output(&args.output, args.png16)?;
    let mut scene = load_scene(&args.scene)?;
    if !args.quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    apply_size(&mut scene, &args.size);
    let s = &mut scene.settings;
    s.samples_per_pixel = args.spp.unwrap_or(s.samples_per_pixel);
    s.max_depth = args.max_depth.unwrap_or(s.max_depth);
    s.min_weight = args.min_weight.unwrap_or(s.min_weight);
    s.exposure = args.exposure.unwrap_or(s.exposure);
    s.bvh_quality = args.bvh_quality.unwrap_or(s.bvh_quality);
    if args.adaptive_threshold.is_some() || args.adaptive_level.is_some() {
        let a = s.adaptive.unwrap_or_default();
        s.adaptive = Some(Adaptive {
            threshold: args.adaptive_threshold.unwrap_or(a.threshold),
            max_level: args.adaptive_level.unwrap_or(a.max_level),
        });
    }
    if args.reference {
        *s = s.reference(
            args.spp.unwrap_or(RenderSettings::REFERENCE_SPP),
            args.max_depth
                .unwrap_or(RenderSettings::REFERENCE_MAX_DEPTH),
        );
    }
    s.validate().map_err(Error::Settings)?;
    let settings = *s;
    if let Some(n) = args.frame {
        if scene.animation.is_none() {
            return Err(Error::Settings(format!(
                "--frame {n}: {} has no animation",
                args.scene.display()
            )));
        }
        scene.set_frame(n);
    }

    let pool = thread_pool(args.size.threads)?;
    let threads = pool.current_num_threads();
    let frame: Frame = if args.reference {
        let bar = progress_bar(args.quiet, settings.height as u64, "reference rows");
        let f = pool.install(|| render_scene_reference(&mut scene, &|n| bar.inc(n)));
        bar.finish_and_clear();
        f
    } else {
        let bar = progress_bar(args.quiet, tile_count(&settings), "rendering tiles");
        let f = pool.install(|| render_scene(&mut scene, &|n| bar.inc(n)));
        bar.finish_and_clear();
        f
    };

    write_image(&frame.film, &args.output, format, settings.exposure)?;

    if !args.quiet {
        print_summary(
            &args.output,
            &settings,
            threads,
            &frame,
            start.elapsed(),
            args.reference,
        );
    }
    Ok(())
}

fn print_summary(
    output: &Path,
    settings: &RenderSettings,
    threads: usize,
    frame: &Frame,
    wall: std::time::Duration,
    reference: bool,
) {
    let sampling = match settings.adaptive {
        None => format!("{} spp", settings.samples_per_pixel),
        Some(a) => format!(
            "adaptive, threshold {} max level {}",
            a.threshold, a.max_level
        ),
    };
    eprintln!(
        "wrote {} ({}x{}, {sampling}, max depth {}, {} threads{})",
        output.display(),
        settings.width,
        settings.height,
        settings.max_depth,
        threads,
        if reference {
            ", reference: recursive integrator, min weight 1e-6"
        } else {
            ""
        }
    );
    eprintln!(
        "wall {:.3} s  (systems {:.3} ms of which BVH build {:.3} ms [{} BLAS built, TLAS over {} instances, {}], render {:.3} s)",
        wall.as_secs_f64(),
        frame.systems_time.as_secs_f64() * 1e3,
        frame.accel.total_time().as_secs_f64() * 1e3,
        frame.accel.blas_builds,
        frame.accel.tlas_instances,
        settings.bvh_quality.name(),
        frame.render_time.as_secs_f64()
    );
    let plan = &frame.plan;
    let waves: Vec<&str> = [
        (plan.shadow_wave, "shadow"),
        (plan.reflection_wave, "reflection"),
        (plan.refraction_wave, "refraction"),
    ]
    .iter()
    .filter_map(|&(on, name)| on.then_some(name))
    .collect();
    eprintln!(
        "planned waves: camera{}{}  ({} lights, {} dropped with zero power)",
        if waves.is_empty() { "" } else { ", " },
        waves.join(", "),
        plan.lights.len(),
        plan.dark_lights
    );
    eprintln!("{}", frame.stats);
    eprintln!(
        "{:.2} Mrays/s",
        frame.stats.rays_traced() as f64 / frame.render_time.as_secs_f64().max(1e-9) / 1e6
    );
}

fn animate(args: AnimateArgs) -> Result<(), Error> {
    let start = Instant::now();
    // Check the pattern and the output format before any work.
    let first_path = sequence::frame_path(&args.output, 0)?;
    let format = check_output(&first_path, args.png16)?;
    let mut scene = load_scene_with_animation(&args.scene, args.animation.as_deref())?;
    if !args.quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    let Some(animation) = scene.animation.clone() else {
        return Err(Error::Settings(format!(
            "{} has no animation",
            args.scene.display()
        )));
    };
    apply_size(&mut scene, &args.size);
    let s = &mut scene.settings;
    s.samples_per_pixel = args.spp.unwrap_or(s.samples_per_pixel);
    s.max_depth = args.max_depth.unwrap_or(s.max_depth);
    s.validate().map_err(Error::Settings)?;
    let settings = *s;
    let range = match &args.frames {
        Some(f) => sequence::parse_frames(f)?,
        None => animation.frames,
    };
    let shard = match &args.shard {
        Some(s) => sequence::parse_shard(s)?,
        None => (0, 1),
    };
    let frames: Vec<u32> = sequence::shard_frames(range, shard).collect();
    let pool = thread_pool(args.size.threads)?;

    let bars = indicatif::MultiProgress::with_draw_target(
        if args.quiet || !std::io::stderr().is_terminal() {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    let frame_bar = bars.add(progress_bar(false, frames.len() as u64, "frames"));
    let tile_bar = bars.add(progress_bar(false, tile_count(&settings), "tiles "));

    struct Row {
        frame: u32,
        seconds: f64,
        what: String,
    }
    let mut rows = Vec::new();
    let mut previous: Option<wavetrace::Film> = None;
    for &n in &frames {
        let t0 = Instant::now();
        let changed = scene.set_frame(n);
        let path = sequence::frame_path(&args.output, n)?;
        if args.resume && path.exists() {
            previous = None;
            rows.push(Row {
                frame: n,
                seconds: 0.0,
                what: "exists, skipped (--resume)".into(),
            });
            frame_bar.inc(1);
            continue;
        }
        let what = match (&previous, changed) {
            (Some(film), false) => {
                write_image(film, &path, format, settings.exposure)?;
                "unchanged: previous frame reused".to_string()
            }
            _ => {
                tile_bar.reset();
                let frame = pool.install(|| render_scene(&mut scene, &|k| tile_bar.inc(k)));
                write_image(&frame.film, &path, format, settings.exposure)?;
                let what = format!(
                    "{} BLAS built, TLAS over {} instances: BVH {:.2} ms; {} rays",
                    frame.accel.blas_builds,
                    frame.accel.tlas_instances,
                    frame.accel.total_time().as_secs_f64() * 1e3,
                    frame.stats.rays_traced()
                );
                previous = Some(frame.film);
                what
            }
        };
        rows.push(Row {
            frame: n,
            seconds: t0.elapsed().as_secs_f64(),
            what,
        });
        frame_bar.inc(1);
    }
    frame_bar.finish_and_clear();
    tile_bar.finish_and_clear();
    if !args.quiet {
        eprintln!(
            "wrote {} frames of {}..{} (shard {}/{}) to {} in {:.3} s",
            frames.len(),
            range.0,
            range.1,
            shard.0,
            shard.1,
            args.output.display(),
            start.elapsed().as_secs_f64()
        );
        for r in &rows {
            eprintln!("  frame {:>5}  {:>8.3} s  {}", r.frame, r.seconds, r.what);
        }
    }
    Ok(())
}

fn compare_images(args: CompareArgs) -> Result<(), Failure> {
    let diff_format = match &args.diff {
        Some(p) => Some(check_output(p, false)?),
        None => None,
    };
    if diff_format.is_some_and(|f| f != OutputFormat::Png8) {
        return Err(Error::Settings("--diff writes a PNG: give it a .png name".into()).into());
    }
    let a = read_image(&args.a)?;
    let b = read_image(&args.b)?;
    let m = compare(&a, &b, args.tolerance).map_err(|message| Error::Image {
        path: args.a.clone(),
        message: format!(
            "{message} ({} against {})",
            args.a.display(),
            args.b.display()
        ),
    })?;
    println!("rmse          {:.6e}", m.rmse);
    println!("psnr          {:.3} dB (peak 1)", m.psnr);
    println!("mean abs      {:.6e}", m.mean_abs);
    println!("max abs       {:.6e}", m.max_abs);
    println!("relative mse  {:.6e}", m.rel_mse);
    println!(
        "over {:.3e}   {:.4}% of pixels",
        m.tolerance,
        m.over_tolerance * 100.0
    );
    if let Some(path) = &args.diff {
        write_image(&diff_image(&a, &b, None), path, OutputFormat::Png8, 1.0)?;
    }
    if let Some(max) = args.max_rmse
        && (m.rmse.is_nan() || m.rmse > max)
    {
        eprintln!("rmse {:.6e} exceeds --max-rmse {max:e}", m.rmse);
        return Err(Failure::Verdict);
    }
    Ok(())
}

fn run_sweep(args: SweepArgs) -> Result<(), Error> {
    let reference = read_image(&args.reference)?;
    let mut scene = load_scene(&args.scene)?;
    apply_size(&mut scene, &args.size);
    if (scene.settings.width, scene.settings.height) != (reference.width, reference.height) {
        return Err(Error::Settings(format!(
            "the reference {} is {}x{} but the sweep renders {}x{}: pass --width/--height",
            args.reference.display(),
            reference.width,
            reference.height,
            scene.settings.width,
            scene.settings.height
        )));
    }
    if !args.out_dir.is_dir() {
        return Err(Error::Settings(format!(
            "output folder {} does not exist",
            args.out_dir.display()
        )));
    }
    let grid = sweep::default_grid(&scene.settings);
    let pool = thread_pool(args.size.threads)?;
    let bar = progress_bar(args.quiet, grid.len() as u64, "sweeping");
    let points = pool.install(|| {
        sweep::run_sweep(&args.scene, &reference, &grid, args.repeats, &|n| {
            bar.inc(n)
        })
    })?;
    bar.finish_and_clear();

    let stem = args
        .scene
        .file_stem()
        .map_or("sweep".to_string(), |s| s.to_string_lossy().into_owned());
    let csv = args.out_dir.join(format!("{stem}.csv"));
    let svg = args.out_dir.join(format!("{stem}.svg"));
    sweep::write_text(&csv, &sweep::csv(&points))?;
    let title = format!(
        "{} at {}x{}, {} threads: time against error",
        args.scene.display(),
        reference.width,
        reference.height,
        pool.current_num_threads()
    );
    sweep::write_text(&svg, &sweep::svg(&points, &title))?;
    println!("{}", sweep::pareto_table(&points));
    eprintln!("wrote {} and {}", csv.display(), svg.display());
    Ok(())
}
