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
use hecs::{Entity, World};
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
use crate::systems::accel::BlasHandle;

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
                    |_, h| hits += h.iter().filter(|h| h.is_hit()).count() as u64,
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

/// One measurement: the BVH builds and the best of `passes` passes.
#[derive(Clone, Debug)]
pub struct RayBench {
    pub triangles: u32,
    /// Each build's time, the first (in a process that has not yet built
    /// one: its memory fresh from the system) first.
    pub builds: Vec<Duration>,
    pub rays: u64,
    pub hits: u64,
    pub best: Duration,
}

impl RayBench {
    pub fn mrays_per_second(&self) -> f64 {
        self.rays as f64 / self.best.as_secs_f64() / 1e6
    }

    /// The median and the fastest of the builds after the first, as
    /// `embree.sh` times Embree's (one build to warm up, then the median
    /// of those that follow); `None` for a single build.
    pub fn warm_builds(&self) -> Option<(Duration, Duration)> {
        let mut warm = self.builds.get(1..).filter(|w| !w.is_empty())?.to_vec();
        warm.sort();
        Some((warm[warm.len() / 2], warm[0]))
    }
}

/// Builds `scene`'s BVH (the frame systems) `builds` times, each from
/// scratch with the previous one freed, and traces `rays` `passes` times
/// through the last, keeping the fastest pass.
pub fn run(scene: &mut Scene, rays: &RayBatch, query: Query, passes: u32, builds: u32) -> RayBench {
    let mut times = Vec::new();
    let mut systems = None;
    for _ in 0..builds.max(1) {
        // The previous build is freed first, as Embree's scene is
        // released before the next one is committed.
        drop(systems.take());
        forget_blases(&mut scene.world);
        let start = Instant::now();
        systems = Some(crate::systems::run_frame_systems(scene));
        times.push(start.elapsed());
    }
    let rs = systems.expect("at least one build").render;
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
        builds: times,
        rays: rays.len() as u64,
        hits,
        best,
    }
}

/// Drops the BLASes cached on the mesh entities, so that the next frame
/// builds them again.
fn forget_blases(world: &mut World) {
    let cached: Vec<_> = world
        .query_mut::<(Entity, &BlasHandle)>()
        .into_iter()
        .map(|(e, _)| e)
        .collect();
    for e in cached {
        world
            .remove_one::<BlasHandle>(e)
            .expect("the entity was just queried");
    }
}
