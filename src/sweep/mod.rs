//! Time against error: render a scene over a grid of the quality knobs,
//! measure each render's wall time and its error against a reference image,
//! and report the Pareto front (no other render is both faster and more
//! accurate) as CSV and an SVG plot.

mod svg;

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::image_io::compare::{Metrics, compare};
use crate::image_io::write_atomically;
use crate::render::film::Film;
use crate::settings::{Adaptive, BvhQuality, RenderSettings};

pub use svg::svg;

/// One render of the sweep.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    pub settings: RenderSettings,
    /// Best wall time over the repeats: systems (BVH) + render, in seconds.
    pub seconds: f64,
    pub rays: u64,
    pub metrics: Metrics,
    pub pareto: bool,
}

impl SweepPoint {
    /// "grid 16, depth 8, min weight 0.0001, BVH medium, light samples 4".
    pub fn knobs(&self) -> String {
        format!(
            "{}, depth {}, min weight {}, BVH {}, light samples {}",
            self.anti_aliasing(),
            self.settings.max_depth,
            self.settings.min_weight,
            self.settings.bvh_quality.name(),
            self.settings.light_samples
        )
    }

    /// "grid 16" or "adaptive 0.05/3".
    pub fn anti_aliasing(&self) -> String {
        match self.settings.adaptive {
            None => format!("grid {}", self.settings.samples_per_pixel),
            Some(a) => format!("adaptive {}/{}", a.threshold, a.max_level),
        }
    }
}

/// The knob grid: anti-aliasing (regular k x k grids and Whitted's adaptive
/// scheme) x max depth x culling weight x BVH preset; for a scene with area
/// lights, `light_samples` (1, 4, 16, 64) takes the BVH preset's place.
pub fn default_grid(base: &RenderSettings, area_lights: bool) -> Vec<RenderSettings> {
    let mut aa: Vec<(u32, Option<Adaptive>)> = [1, 4, 9, 16, 36, 64].map(|n| (n, None)).to_vec();
    for (threshold, max_level) in [
        (0.2, 1),
        (0.1, 2),
        (0.05, 2),
        (0.05, 3),
        (0.02, 3),
        (0.01, 4),
    ] {
        aa.push((
            1,
            Some(Adaptive {
                threshold,
                max_level,
            }),
        ));
    }
    let mut out = Vec::new();
    for &(spp, adaptive) in &aa {
        for max_depth in [3, 8] {
            for min_weight in [1e-4, 1e-2] {
                let third: &[(BvhQuality, u32)] = if area_lights {
                    &[
                        (BvhQuality::Medium, 1),
                        (BvhQuality::Medium, 4),
                        (BvhQuality::Medium, 16),
                        (BvhQuality::Medium, 64),
                    ]
                } else {
                    &[
                        (BvhQuality::Fastest, base.light_samples),
                        (BvhQuality::Medium, base.light_samples),
                    ]
                };
                for &(bvh_quality, light_samples) in third {
                    out.push(RenderSettings {
                        samples_per_pixel: spp,
                        adaptive,
                        max_depth,
                        min_weight,
                        bvh_quality,
                        light_samples,
                        ..*base
                    });
                }
            }
        }
    }
    out
}

/// Renders `scene_path` with each of `grid`, `repeats` times each (keeping
/// the fastest), and measures it against `reference`.
pub fn run_sweep(
    scene_path: &Path,
    reference: &Film,
    grid: &[RenderSettings],
    repeats: u32,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<SweepPoint>> {
    let mut points = Vec::with_capacity(grid.len());
    for settings in grid {
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..repeats.max(1) {
            // A fresh load each time: BLAS caching would hide BVH build cost.
            let mut scene = crate::load_scene(scene_path)?;
            scene.settings = *settings;
            let start = Instant::now();
            let frame = crate::render_scene(&mut scene, &|_| {});
            best = best.min(start.elapsed().as_secs_f64());
            last = Some(frame);
        }
        let frame = last.expect("at least one repeat");
        let metrics = compare(&frame.film, reference, 1.0 / 255.0).map_err(|m| Error::Image {
            path: scene_path.to_path_buf(),
            message: format!("against the reference: {m}"),
        })?;
        points.push(SweepPoint {
            settings: *settings,
            seconds: best,
            rays: frame.stats.rays_traced(),
            metrics,
            pareto: false,
        });
        progress(1);
    }
    mark_pareto(&mut points);
    Ok(points)
}

/// Marks the points no other point beats in both time and RMSE.
pub fn mark_pareto(points: &mut [SweepPoint]) {
    let n = points.len();
    for i in 0..n {
        let (t, e) = (points[i].seconds, points[i].metrics.rmse);
        points[i].pareto = !(0..n).any(|j| {
            let (tj, ej) = (points[j].seconds, points[j].metrics.rmse);
            j != i && tj <= t && ej <= e && (tj < t || ej < e)
        });
    }
}

pub fn csv(points: &[SweepPoint]) -> String {
    let mut s = String::from(
        "anti_aliasing,samples_per_pixel,adaptive_threshold,adaptive_level,max_depth,min_weight,bvh_quality,light_samples,seconds,rays,rmse,psnr,mean_abs,max_abs,rel_mse,pareto\n",
    );
    for p in points {
        let st = &p.settings;
        let (th, lv) = st.adaptive.map_or((String::new(), String::new()), |a| {
            (a.threshold.to_string(), a.max_level.to_string())
        });
        let m = &p.metrics;
        let _ = writeln!(
            s,
            "{},{},{th},{lv},{},{},{},{},{:.6},{},{:.6e},{:.3},{:.6e},{:.6e},{:.6e},{}",
            if st.adaptive.is_some() {
                "adaptive"
            } else {
                "grid"
            },
            st.samples_per_pixel,
            st.max_depth,
            st.min_weight,
            st.bvh_quality.name(),
            st.light_samples,
            p.seconds,
            p.rays,
            m.rmse,
            m.psnr,
            m.mean_abs,
            m.max_abs,
            m.rel_mse,
            p.pareto
        );
    }
    s
}

/// A Markdown table of the Pareto points, fastest first.
pub fn pareto_table(points: &[SweepPoint]) -> String {
    let mut front: Vec<&SweepPoint> = points.iter().filter(|p| p.pareto).collect();
    front.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
    let mut s = String::from(
        "| anti-aliasing | max depth | min weight | BVH | light samples | time (s) | RMSE | PSNR (dB) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for p in front {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} | {:.2e} | {:.1} |",
            p.anti_aliasing(),
            p.settings.max_depth,
            p.settings.min_weight,
            p.settings.bvh_quality.name(),
            p.settings.light_samples,
            p.seconds,
            p.metrics.rmse,
            p.metrics.psnr
        );
    }
    s
}

/// Writes `text` to `path` atomically, like every output.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomically(path, |out| {
        out.write_all(text.as_bytes()).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Writes the sweep of `scene` into `dir` as `STEM.csv` and `STEM.svg`
/// (`title` heads the plot); returns both paths.
pub fn write_report(
    dir: &Path,
    scene: &Path,
    points: &[SweepPoint],
    title: &str,
) -> Result<(PathBuf, PathBuf)> {
    let stem = scene
        .file_stem()
        .map_or("sweep".to_string(), |s| s.to_string_lossy().into_owned());
    let csv_path = dir.join(format!("{stem}.csv"));
    let svg_path = dir.join(format!("{stem}.svg"));
    write_text(&csv_path, &csv(points))?;
    write_text(&svg_path, &svg(points, title))?;
    Ok((csv_path, svg_path))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(seconds: f64, rmse: f64) -> SweepPoint {
        SweepPoint {
            settings: RenderSettings::default(),
            seconds,
            rays: 0,
            metrics: Metrics {
                rmse,
                psnr: 0.0,
                mean_abs: 0.0,
                max_abs: 0.0,
                rel_mse: 0.0,
                over_tolerance: 0.0,
                tolerance: 0.0,
            },
            pareto: false,
        }
    }

    #[test]
    fn pareto_front_keeps_only_undominated_points() {
        let mut p = vec![
            point(1.0, 0.1),
            point(2.0, 0.05),
            point(2.0, 0.2),
            point(3.0, 0.05),
            point(0.5, 0.3),
        ];
        mark_pareto(&mut p);
        let front: Vec<bool> = p.iter().map(|p| p.pareto).collect();
        assert_eq!(front, [true, true, false, false, true]);
    }

    #[test]
    fn the_plot_labels_each_pareto_point_with_its_knobs() {
        let mut p = vec![point(1.0, 0.1), point(2.0, 0.05), point(3.0, 0.2)];
        p[1].settings.samples_per_pixel = 16;
        p[1].settings.max_depth = 3;
        mark_pareto(&mut p);
        let svg = svg(&p, "t");
        let labels: Vec<&str> = svg
            .lines()
            .filter(|l| l.contains(r#"class="label""#))
            .collect();
        assert_eq!(labels.len(), 2, "{labels:?}");
        assert!(labels.iter().any(|l| l.contains(&p[0].knobs())));
        assert!(
            labels.iter().any(|l| l.contains("grid 16, depth 3")),
            "{labels:?}"
        );
    }

    #[test]
    fn grid_covers_every_knob() {
        let g = default_grid(&RenderSettings::default(), false);
        assert_eq!(g.len(), 12 * 2 * 2 * 2);
        let a = default_grid(&RenderSettings::default(), true);
        assert_eq!(a.len(), 12 * 2 * 2 * 4);
        assert!(
            [1, 4, 16, 64]
                .iter()
                .all(|&n| a.iter().any(|s| s.light_samples == n))
        );
        assert!(
            g.iter().any(|s| s.adaptive.is_some()) && g.iter().any(|s| s.samples_per_pixel == 64)
        );
        assert!(g.iter().all(|s| s.validate().is_ok()));
    }
}
