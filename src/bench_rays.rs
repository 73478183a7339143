//! `wavetrace bench-rays`: ray throughput on a raw mesh and a ray set, the
//! layout of `../shared/peers/perf` (so that Embree and wavetrace trace the
//! same rays). The mesh's BVH is built as `render` builds it (the frame
//! systems: a BLAS at the default quality and a TLAS over its one
//! instance), and the rays are traced as `render` traces a wave: in chunks,
//! one chunk per worker at a time, through `trace::packet::intersect_batch`
//! or `occluded_batch` (packets of eight where directions agree).

use std::path::Path;
use std::time::{Duration, Instant};

use glam::{DAffine3, DVec3, Vec3A};
use hecs::World;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::material::Material;
use crate::render::rays::RayBatch;
use crate::render::scene::RenderScene;
use crate::render::trace::packet::{PacketStacks, intersect_batch, occluded_batch};
use crate::scene::Scene;
use crate::scene::components::{Camera, GlobalTransform, MaterialRef, Name, Shape, Transform};
use crate::scene::meshfile::raw::{read_raw, read_words};
use crate::settings::RenderSettings;

/// What is asked of each ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Query {
    /// The closest hit (`trace::packet::intersect_batch`); a hit is any.
    Closest,
    /// Whether anything lies before `t_max` (`trace::packet::occluded_batch`).
    Any,
}

/// Rays per chunk: about a render tile's wave.
const CHUNK: usize = 4096;

/// A raw mesh as a scene: one instance at the identity, the camera at the
/// origin, so render space is world space and the rays need no shift.
pub fn mesh_scene(prefix: &Path) -> Result<Scene> {
    let file = read_raw(prefix)?;
    let mut world = World::new();
    world.spawn((Camera {
        position: DVec3::ZERO,
        look_at: DVec3::Z,
        up: DVec3::Y,
        vfov_deg: 40.0,
    },));
    let mesh = world.spawn((Name("mesh".into()), file.geometry));
    let material = world.spawn((Name("matte".into()), Material::default()));
    world.spawn((
        Name("instance".into()),
        Transform::default(),
        GlobalTransform(DAffine3::IDENTITY),
        Shape::Mesh(mesh),
        MaterialRef(material),
    ));
    Ok(Scene {
        world,
        settings: RenderSettings::default(),
        background: glam::Vec3::ZERO,
        ambient_light: glam::Vec3::ZERO,
        shadows: Default::default(),
        source: prefix.to_path_buf(),
        warnings: Vec::new(),
        animation: None,
        frame: None,
    })
}

/// Reads a ray file: little-endian float32 rows `ox oy oz dx dy dz tmax 0`.
/// Rays must be finite with a non-zero direction and `tmax > 0` (infinite
/// allowed).
pub fn read_rays(path: &Path) -> Result<RayBatch> {
    let words = read_words(path, 8)?;
    let mut rays = RayBatch::with_capacity(words.len() / 8);
    for (i, row) in words.chunks_exact(8).enumerate() {
        let v = |k: usize| f32::from_le_bytes(row[k]);
        let o = Vec3A::new(v(0), v(1), v(2));
        let d = Vec3A::new(v(3), v(4), v(5));
        let t_max = v(6);
        if !o.is_finite() || !d.is_finite() || d == Vec3A::ZERO || !(t_max > 0.0) {
            return Err(Error::Mesh {
                file: path.to_path_buf(),
                message: format!("ray {i} is not a finite ray with a direction and tmax > 0"),
            });
        }
        rays.push(o, d, t_max);
    }
    Ok(rays)
}

/// Traces every ray of `rays` for `query` on the current rayon pool and
/// returns how many hit (closest) or are occluded (any).
pub fn trace_all(scene: &RenderScene, rays: &RayBatch, query: Query) -> u64 {
    let chunks = rays.len().div_ceil(CHUNK);
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            let range = c * CHUNK..((c + 1) * CHUNK).min(rays.len());
            let mut stacks = PacketStacks::default();
            let mut hits = 0u64;
            match query {
                Query::Closest => intersect_batch(
                    scene,
                    rays,
                    range,
                    &mut stacks,
                    #[inline(always)]
                    |_, h| hits += h.is_hit() as u64,
                ),
                Query::Any => occluded_batch(
                    scene,
                    rays,
                    range,
                    &mut stacks,
                    #[inline(always)]
                    |_, blocked| hits += blocked as u64,
                ),
            }
            hits
        })
        .sum()
}

/// One measurement: the BVH build and the best of `passes` passes.
#[derive(Clone, Copy, Debug)]
pub struct RayBench {
    pub triangles: u32,
    pub build: Duration,
    pub rays: u64,
    pub hits: u64,
    pub best: Duration,
}

impl RayBench {
    pub fn mrays_per_second(&self) -> f64 {
        self.rays as f64 / self.best.as_secs_f64() / 1e6
    }
}

/// Builds `scene`'s BVH (the frame systems) and traces `rays` `passes`
/// times, keeping the fastest.
pub fn run(scene: &mut Scene, rays: &RayBatch, query: Query, passes: u32) -> RayBench {
    let start = Instant::now();
    let systems = crate::systems::run_frame_systems(scene);
    let build = start.elapsed();
    let rs = systems.render;
    let triangles = rs.meshes.iter().map(|m| m.triangles.len() as u32).sum();
    let mut best = Duration::MAX;
    let mut hits = 0;
    for _ in 0..passes.max(1) {
        let t = Instant::now();
        hits = trace_all(&rs, rays, query);
        best = best.min(t.elapsed());
    }
    RayBench {
        triangles,
        build,
        rays: rays.len() as u64,
        hits,
        best,
    }
}
