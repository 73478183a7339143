//! The `wavetrace` command line: argument parsing, progress and the summary.
//! The work is done by the library.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use wavetrace::image_io::{check_output, write_image};
use wavetrace::{Error, load_scene, render_scene, tile_count};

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
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (RON).
    scene: PathBuf,
    /// Output image: .png (8-bit sRGB), .exr (linear float), .hdr (RGBE).
    #[arg(short, long)]
    output: PathBuf,
    /// Image width in pixels (overrides the scene).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene).
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel, a square k*k on a regular sub-pixel grid.
    #[arg(long)]
    spp: Option<u32>,
    /// Deepest reflection/refraction ray traced.
    #[arg(long)]
    max_depth: Option<u32>,
    /// Cull secondary rays whose weight is below this (0 disables culling).
    #[arg(long)]
    min_weight: Option<f32>,
    /// Linear exposure scale for PNG output.
    #[arg(long)]
    exposure: Option<f32>,
    /// Write 16-bit PNG instead of 8-bit.
    #[arg(long)]
    png16: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn render(args: RenderArgs) -> Result<(), Error> {
    let start = Instant::now();
    let format = check_output(&args.output, args.png16)?;
    let mut scene = load_scene(&args.scene)?;
    let s = &mut scene.settings;
    s.width = args.width.unwrap_or(s.width);
    s.height = args.height.unwrap_or(s.height);
    s.samples_per_pixel = args.spp.unwrap_or(s.samples_per_pixel);
    s.max_depth = args.max_depth.unwrap_or(s.max_depth);
    s.min_weight = args.min_weight.unwrap_or(s.min_weight);
    s.exposure = args.exposure.unwrap_or(s.exposure);
    s.validate().map_err(Error::Settings)?;
    let settings = *s;

    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(Error::Settings("--threads must be at least 1".into()));
        }
        pool = pool.num_threads(n);
    }
    let pool = pool
        .build()
        .map_err(|e| Error::Settings(format!("cannot start worker threads: {e}")))?;
    let threads = pool.current_num_threads();

    let bar = if args.quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::with_draw_target(
            Some(tile_count(&settings)),
            ProgressDrawTarget::stderr(),
        );
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} tiles {elapsed} (eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar
    };
    let frame = pool.install(|| render_scene(&mut scene, &|n| bar.inc(n)));
    bar.finish_and_clear();

    write_image(&frame.film, &args.output, format, settings.exposure)?;

    if !args.quiet {
        let wall = start.elapsed();
        let rays = frame.stats.rays_traced();
        eprintln!(
            "wrote {} ({}x{}, {} spp, max depth {}, {} threads)",
            args.output.display(),
            settings.width,
            settings.height,
            settings.samples_per_pixel,
            settings.max_depth,
            threads
        );
        eprintln!(
            "wall {:.3} s  (systems {:.3} ms of which BVH build {:.3} ms [{} BLAS built, TLAS over {} instances], render {:.3} s)",
            wall.as_secs_f64(),
            frame.systems_time.as_secs_f64() * 1e3,
            frame.accel.total_time().as_secs_f64() * 1e3,
            frame.accel.blas_builds,
            frame.accel.tlas_instances,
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
            rays as f64 / frame.render_time.as_secs_f64().max(1e-9) / 1e6
        );
    }
    Ok(())
}
