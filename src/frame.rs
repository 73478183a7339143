//! A rendered frame, what it cost, and the summary the command line prints.

use std::fmt;
use std::path::Path;
use std::time::Duration;

use crate::render::film::Film;
use crate::render::stats::RenderStats;
use crate::settings::RenderSettings;
use crate::systems::{AccelStats, FramePlan};

/// Which integrator rendered a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// The breadth-first wave loop.
    Waves,
    /// The recursive reference integrator.
    Reference,
}

/// A rendered frame and what it cost.
pub struct Frame {
    pub film: Film,
    pub stats: RenderStats,
    pub accel: AccelStats,
    /// What the planner decided this frame needs.
    pub plan: FramePlan,
    /// What it was rendered with.
    pub settings: RenderSettings,
    pub integrator: Integrator,
    /// Worker threads of the pool it was rendered on.
    pub threads: usize,
    /// Systems (transforms, BVH, plan, extract).
    pub systems_time: Duration,
    /// Tracing and shading.
    pub render_time: Duration,
}

impl Frame {
    /// What `render` prints once the frame is written to `output`, `wall`
    /// being the whole command's time.
    pub fn summary<'a>(&'a self, output: &'a Path, wall: Duration) -> Summary<'a> {
        Summary {
            frame: self,
            output,
            wall,
        }
    }

    /// Rays traced per second of render time.
    pub fn mrays_per_second(&self) -> f64 {
        self.stats.rays_traced() as f64 / self.render_time.as_secs_f64().max(1e-9) / 1e6
    }
}

/// A frame's summary (see [`Frame::summary`]).
pub struct Summary<'a> {
    frame: &'a Frame,
    output: &'a Path,
    wall: Duration,
}

impl fmt::Display for Summary<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Summary {
            frame,
            output,
            wall,
        } = self;
        let s = &frame.settings;
        let sampling = match s.adaptive {
            None => format!("{} spp", s.samples_per_pixel),
            Some(a) => format!(
                "adaptive, threshold {} max level {}",
                a.threshold, a.max_level
            ),
        };
        let reference = match frame.integrator {
            Integrator::Reference => ", reference: recursive integrator, min weight 1e-6",
            Integrator::Waves => "",
        };
        writeln!(
            f,
            "wrote {} ({}x{}, {sampling}, max depth {}, {} threads{reference})",
            output.display(),
            s.width,
            s.height,
            s.max_depth,
            frame.threads,
        )?;
        writeln!(
            f,
            "wall {:.3} s  (systems {:.3} ms of which BVH build {:.3} ms [{} BLAS built, TLAS over {} instances, {}], render {:.3} s)",
            wall.as_secs_f64(),
            frame.systems_time.as_secs_f64() * 1e3,
            frame.accel.total_time().as_secs_f64() * 1e3,
            frame.accel.blas_builds,
            frame.accel.tlas_instances,
            s.bvh_quality.name(),
            frame.render_time.as_secs_f64()
        )?;
        let plan = &frame.plan;
        let waves: Vec<&str> = [
            (plan.shadow_wave, "shadow"),
            (plan.area_wave, "area-light shadow"),
            (plan.reflection_wave, "reflection"),
            (plan.refraction_wave, "refraction"),
        ]
        .iter()
        .filter_map(|&(on, name)| on.then_some(name))
        .collect();
        writeln!(
            f,
            "planned waves: camera{}{}  ({} lights, {} dropped with zero power)",
            if waves.is_empty() { "" } else { ", " },
            waves.join(", "),
            plan.lights.len(),
            plan.dark_lights
        )?;
        if frame.accel.dropped_instances > 0 {
            writeln!(
                f,
                "warning: {} instances left out: their bounds are not finite or reach past {:e}",
                frame.accel.dropped_instances,
                crate::systems::accel::MAX_RENDER_EXTENT
            )?;
        }
        writeln!(f, "{}", frame.stats)?;
        write!(f, "{:.2} Mrays/s", frame.mrays_per_second())
    }
}
