//! The command line's arguments: one clap struct per subcommand, the shared
//! quality and size flags coming from the library's `settings::Overrides`.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use wavetrace::settings::flags::{parse_count, parse_natural};
use wavetrace::settings::{ImageSize, Overrides};

#[derive(Parser)]
#[command(
    name = "wavetrace",
    version,
    about = "A data-oriented Whitted ray tracer"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene to an image (.png, .exr or .hdr, by extension).
    Render(RenderArgs),
    /// Render an animated scene (RON or glTF) to numbered images.
    Animate(AnimateArgs),
    /// Compare two images of the same size (EXR, HDR or PNG; PNG is sRGB-decoded).
    Compare(CompareArgs),
    /// Render a scene over a grid of quality knobs and plot time against error.
    Sweep(SweepArgs),
    /// Ray throughput on a raw mesh and ray set (../shared/peers/perf layout).
    BenchRays(BenchRaysArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions { shell: clap_complete::Shell },
}

#[derive(clap::Args)]
pub struct BenchRaysArgs {
    /// The mesh: PREFIX_verts.f32 (float32 x y z) and PREFIX_tris.u32 (uint32 i j k).
    #[arg(long)]
    pub mesh: PathBuf,
    /// The rays: float32 rows `ox oy oz dx dy dz tmax 0`.
    #[arg(long)]
    pub rays: PathBuf,
    /// closest (the nearest hit) or any (occlusion before tmax).
    #[arg(long, value_enum)]
    pub query: wavetrace::bench_rays::Query,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_count)]
    pub threads: Option<u32>,
    /// Passes over the rays; the fastest is reported.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = parse_count)]
    pub passes: u32,
    /// BVH builds, each from scratch: the first is reported, and with more
    /// than one the median and fastest of the rest, as `embree.sh` times
    /// Embree's builds (one to warm up, then the median of three: 4).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = parse_count)]
    pub builds: u32,
    /// BVH build preset: fastest, very-fast, fast, medium, slow, very-slow
    /// (default: render's default).
    #[arg(long, value_parser = wavetrace::settings::BvhQuality::parse)]
    pub bvh_quality: Option<wavetrace::settings::BvhQuality>,
}

/// What `render` and `animate` share: the quality, size and exposure
/// overrides, threads, the PNG depth and quietness.
#[derive(clap::Args)]
pub struct Common {
    #[command(flatten)]
    pub overrides: Overrides,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_count)]
    pub threads: Option<u32>,
    /// Write 16-bit PNG instead of 8-bit.
    #[arg(long)]
    pub png16: bool,
    /// Replace an existing output file even if it is read-only (refused
    /// by default, so a protected image is never lost).
    #[arg(long)]
    pub replace_read_only: bool,
    /// No progress bars and no summary.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene: a RON file, or a model (.gltf, .glb, .obj, .ply) rendered on its own.
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB), .exr (linear float), .hdr (RGBE).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub common: Common,
    /// Render the reference: the recursive integrator, 256 spp (or --spp),
    /// max depth 32 (or --max-depth), culling only below 1e-6 of a sample.
    #[arg(long)]
    pub reference: bool,
    /// Render the scene posed at this frame of its animation.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_natural)]
    pub frame: Option<u32>,
}

#[derive(clap::Args)]
pub struct AnimateArgs {
    /// The scene: RON with an `animation` section, or a glTF file.
    pub scene: PathBuf,
    /// Output pattern; the run of # is the zero-padded frame number.
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub common: Common,
    /// Frames A..B (B exclusive); default: the scene's own range.
    #[arg(long)]
    pub frames: Option<String>,
    /// Render only shard i of n (every n-th frame from A + i), or `auto`:
    /// i and n from a Slurm job array or a Kubernetes Indexed Job.
    #[arg(long)]
    pub shard: Option<String>,
    /// Skip frames whose image already exists (complete: files are renamed into place).
    #[arg(long)]
    pub resume: bool,
    /// The glTF animation to play (default: the first).
    #[arg(long)]
    pub animation: Option<String>,
}

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The image under test.
    pub a: PathBuf,
    /// The reference image.
    pub b: PathBuf,
    /// Per-pixel tolerance (largest channel difference) for the share of pixels over it.
    #[arg(long, default_value_t = 1.0 / 255.0)]
    pub tolerance: f64,
    /// Write a false-colour error image with a legend (PNG).
    #[arg(long)]
    pub diff: Option<PathBuf>,
    /// Colour the diff image on a log scale (four decades below the largest error).
    #[arg(long, requires = "diff")]
    pub log: bool,
    /// Exit with status 1 when the RMSE exceeds this.
    #[arg(long)]
    pub max_rmse: Option<f64>,
}

#[derive(clap::Args)]
pub struct SweepArgs {
    /// The scene file (RON).
    pub scene: PathBuf,
    /// Reference image of the scene at the sweep's size (see `render --reference`).
    #[arg(long)]
    pub reference: PathBuf,
    /// Folder for SCENE.csv and SCENE.svg.
    #[arg(short, long, default_value = ".")]
    pub out_dir: PathBuf,
    #[command(flatten)]
    pub size: ImageSize,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_count)]
    pub threads: Option<u32>,
    /// Renders per setting; the fastest counts.
    #[arg(long, default_value_t = 2)]
    pub repeats: u32,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}
