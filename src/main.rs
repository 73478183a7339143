//! The `wavetrace` command line: what each subcommand does with its
//! arguments ([`args`]), progress bars and summaries. The work is done by
//! the library.

use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Instant;

mod args;

/// Large blocks on transparent huge pages: the BVH build's fresh buffers
/// fault a page in 512 times less often ([`wavetrace::alloc`]).
#[global_allocator]
static ALLOC: wavetrace::alloc::HugePageAlloc = wavetrace::alloc::HugePageAlloc;

use clap::Parser;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use wavetrace::budget::check_frame_memory;
use wavetrace::image_io::compare::{DiffScale, compare, diff_image_scaled};
use wavetrace::image_io::{OutputFormat, check_output, prepare_folder, read_image, write_image};
use wavetrace::sequence::{ImageFiles, SequenceProgress, frame_path};
use wavetrace::settings::{Look, Overrides};

use args::{AnimateArgs, BenchRaysArgs, Cli, Command, CompareArgs, RenderArgs, SweepArgs};
use wavetrace::{
    Error, RenderSettings, Scene, load_scene, load_scene_with_animation, render_scene,
    render_scene_reference, sequence, sweep, tile_count,
};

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
        Command::BenchRays(args) => bench_rays(args).map_err(Failure::from),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "wavetrace", &mut script);
            stdout(&String::from_utf8_lossy(&script));
            Ok(())
        }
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

fn thread_pool(threads: Option<u32>) -> Result<rayon::ThreadPool, Error> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        // At least 1: `parse_count` refuses 0.
        pool = pool.num_threads(n as usize);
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

/// Writes `text` to standard output; a closed pipe (`| head -1`) ends the
/// output quietly instead of panicking.
fn stdout(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush())
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        eprintln!("error: writing to standard output: {e}");
    }
}

fn warn(quiet: bool, scene: &Scene) {
    if !quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
}

fn skipped_count(reports: &[sequence::FrameReport]) -> usize {
    reports
        .iter()
        .filter(|r| r.outcome == sequence::Outcome::Skipped)
        .count()
}

/// Warns about flags given that this render will not use.
fn warn_unused(quiet: bool, o: &Overrides, png16: bool, format: OutputFormat, s: &RenderSettings) {
    if quiet {
        return;
    }
    if png16 && format != OutputFormat::Png16 {
        eprintln!("warning: --png16 is ignored: the output is not a PNG");
    }
    if o.spp.is_some() && s.adaptive.is_some() {
        eprintln!(
            "warning: --spp is ignored: adaptive anti-aliasing chooses its own samples (see --adaptive-level)"
        );
    }
}

fn render(args: RenderArgs) -> Result<(), Error> {
    let start = Instant::now();
    let format = check_output(
        &args.output,
        args.common.png16,
        args.common.replace_read_only,
    )?;
    let mut scene = load_scene(&args.scene)?;
    warn(args.common.quiet, &scene);
    let o = &args.common.overrides;
    o.apply(&mut scene.settings);
    warn_unused(
        args.common.quiet,
        o,
        args.common.png16,
        format,
        &scene.settings,
    );
    if args.reference {
        scene.settings = scene.settings.reference(
            o.spp.unwrap_or(RenderSettings::REFERENCE_SPP),
            o.max_depth.unwrap_or(RenderSettings::REFERENCE_MAX_DEPTH),
        );
    }
    scene.settings.validate().map_err(Error::Settings)?;
    if let Some(n) = args.frame {
        if scene.animation.is_none() {
            return Err(Error::Settings(format!(
                "--frame {n}: {} has no animation",
                args.scene.display()
            )));
        }
        scene.frame = Some(n);
    }

    let pool = thread_pool(args.common.threads)?;
    let settings = scene.settings;
    check_frame_memory(&settings, format, pool.current_num_threads())?;
    let frame = if args.reference {
        let bar = progress_bar(args.common.quiet, settings.height as u64, "reference rows");
        let f = pool.install(|| render_scene_reference(&mut scene, &|n| bar.inc(n)));
        bar.finish_and_clear();
        f
    } else {
        let bar = progress_bar(args.common.quiet, tile_count(&settings), "rendering tiles");
        let f = pool.install(|| render_scene(&mut scene, &|n| bar.inc(n)));
        bar.finish_and_clear();
        f
    };
    // On the render's workers: the pixels' encoding is spread over them.
    pool.install(|| write_image(&frame.film, &args.output, format, settings.look()))?;
    if !args.common.quiet {
        eprintln!("{}", frame.summary(&args.output, start.elapsed()));
    }
    Ok(())
}

fn animate(args: AnimateArgs) -> Result<(), Error> {
    let start = Instant::now();
    // Check the pattern and the output format before any work.
    let format = check_output(
        &frame_path(&args.output, 0)?,
        args.common.png16,
        args.common.replace_read_only,
    )?;
    let mut scene = load_scene_with_animation(&args.scene, args.animation.as_deref())?;
    warn(args.common.quiet, &scene);
    let Some(animation) = &scene.animation else {
        return Err(Error::Settings(format!(
            "{} has no animation",
            args.scene.display()
        )));
    };
    let range = match &args.frames {
        Some(f) => sequence::parse_frames(f)?,
        None => animation.frames,
    };
    let shard = match &args.shard {
        Some(s) if s.trim() == "auto" => sequence::shard_from_env(|k| std::env::var(k).ok())?,
        Some(s) => sequence::parse_shard(s)?,
        None => (0, 1),
    };
    args.common.overrides.apply(&mut scene.settings);
    warn_unused(
        args.common.quiet,
        &args.common.overrides,
        args.common.png16,
        format,
        &scene.settings,
    );
    scene.settings.validate().map_err(Error::Settings)?;
    let settings = scene.settings;
    let frames = sequence::shard_frames(range, shard);
    let frame_count = sequence::shard_len(range, shard);
    let pool = thread_pool(args.common.threads)?;
    check_frame_memory(&settings, format, pool.current_num_threads())?;

    let bars =
        MultiProgress::with_draw_target(if args.common.quiet || !std::io::stderr().is_terminal() {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        });
    let frame_bar = bars.add(progress_bar(false, frame_count, "frames"));
    let tile_bar = bars.add(progress_bar(false, tile_count(&settings), "tiles "));
    let mut sink = ImageFiles {
        pattern: &args.output,
        format,
        look: settings.look(),
        resume: args.resume,
        replace_read_only: args.common.replace_read_only,
    };
    let progress = SequenceProgress {
        tile: &|k| tile_bar.inc(k),
        frame: &|_| {
            frame_bar.inc(1);
            tile_bar.reset();
        },
    };
    let reports =
        pool.install(|| sequence::render_sequence(&mut scene, frames, &mut sink, &progress))?;
    frame_bar.finish_and_clear();
    tile_bar.finish_and_clear();
    if !args.common.quiet {
        let skipped = match skipped_count(&reports) {
            0 => String::new(),
            n => format!(", skipped {n} already written (--resume)"),
        };
        eprintln!(
            "wrote {} frames{skipped} of {}..{} (shard {}/{}) to {} in {:.3} s",
            reports.len() - skipped_count(&reports),
            range.0,
            range.1,
            shard.0,
            shard.1,
            args.output.display(),
            start.elapsed().as_secs_f64()
        );
        for r in &reports {
            eprintln!("  {r}");
        }
    }
    Ok(())
}

fn compare_images(args: CompareArgs) -> Result<(), Failure> {
    let diff_format = match &args.diff {
        Some(p) => Some(check_output(p, false, false)?),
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
    stdout(&format!("{m}\n"));
    if let Some(path) = &args.diff {
        let scale = if args.log {
            DiffScale::Log
        } else {
            DiffScale::Linear
        };
        let diff = diff_image_scaled(&a, &b, None, scale);
        write_image(&diff, path, OutputFormat::Png8, Look::PLAIN)?;
    }
    if let Some(max) = args.max_rmse
        && (m.rmse.is_nan() || m.rmse > max)
    {
        eprintln!("rmse {:.6e} exceeds --max-rmse {max:e}", m.rmse);
        return Err(Failure::Verdict);
    }
    Ok(())
}

fn bench_rays(args: BenchRaysArgs) -> Result<(), Error> {
    let mut scene = wavetrace::bench_rays::mesh_scene(&args.mesh)?;
    if let Some(q) = args.bvh_quality {
        scene.settings.bvh_quality = q;
    }
    let rays = wavetrace::bench_rays::read_rays(&args.rays)?;
    let pool = thread_pool(args.threads)?;
    let threads = pool.current_num_threads();
    let r = pool.install(|| {
        wavetrace::bench_rays::run(&mut scene, &rays, args.query, args.passes, args.builds)
    });
    let query = match args.query {
        wavetrace::bench_rays::Query::Closest => "closest",
        wavetrace::bench_rays::Query::Any => "any",
    };
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let warm = r.warm_builds().map_or(String::new(), |(median, best)| {
        format!(
            "; then median {:.1} ms, best {:.1} ms of {} more",
            ms(median),
            ms(best),
            r.builds.len() - 1
        )
    });
    stdout(&format!(
        "mesh {}: {} triangles; BVH build {:.1} ms{warm} ({threads} threads, {}, {} kernels)\n{query}: {} rays, {} hits, {:.2} Mrays/s\n",
        args.mesh.display(),
        r.triangles,
        ms(r.builds[0]),
        scene.settings.bvh_quality.name(),
        wavetrace::geom::simd::Level::active().name(),
        r.rays,
        r.hits,
        r.mrays_per_second()
    ));
    Ok(())
}

fn run_sweep(args: SweepArgs) -> Result<(), Error> {
    let reference = read_image(&args.reference)?;
    let mut scene = load_scene(&args.scene)?;
    args.size.apply(&mut scene.settings);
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
    prepare_folder(&args.out_dir).map_err(|source| Error::Io {
        path: args.out_dir.clone(),
        source,
    })?;
    let area_lights = wavetrace::systems::plan::plan_frame(&scene.world).area_wave;
    let grid = sweep::default_grid(&scene.settings, area_lights);
    let pool = thread_pool(args.threads)?;
    let bar = progress_bar(args.quiet, grid.len() as u64, "sweeping");
    let points = pool.install(|| {
        sweep::run_sweep(&args.scene, &reference, &grid, args.repeats, &|n| {
            bar.inc(n)
        })
    })?;
    bar.finish_and_clear();

    let title = format!(
        "{} at {}x{}, {} threads: time against error",
        args.scene.display(),
        reference.width,
        reference.height,
        pool.current_num_threads()
    );
    let (csv, svg) = sweep::write_report(&args.out_dir, &args.scene, &points, &title)?;
    stdout(&format!("{}\n", sweep::pareto_table(&points)));
    eprintln!("wrote {} and {}", csv.display(), svg.display());
    Ok(())
}
