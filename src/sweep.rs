//! Time against error: render a scene over a grid of the quality knobs,
//! measure each render's wall time and its error against a reference image,
//! and report the Pareto front (no other render is both faster and more
//! accurate) as CSV and an SVG plot.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::image_io::compare::{Metrics, compare};
use crate::render::film::Film;
use crate::settings::{Adaptive, BvhQuality, RenderSettings};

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
    /// "grid 16, depth 8, min weight 0.0001, BVH medium".
    pub fn knobs(&self) -> String {
        format!(
            "{}, depth {}, min weight {}, BVH {}",
            self.anti_aliasing(),
            self.settings.max_depth,
            self.settings.min_weight,
            self.settings.bvh_quality.name()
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
/// scheme) x max depth x culling weight x BVH preset.
pub fn default_grid(base: &RenderSettings) -> Vec<RenderSettings> {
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
                for bvh_quality in [BvhQuality::Fastest, BvhQuality::Medium] {
                    out.push(RenderSettings {
                        samples_per_pixel: spp,
                        adaptive,
                        max_depth,
                        min_weight,
                        bvh_quality,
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
        "anti_aliasing,samples_per_pixel,adaptive_threshold,adaptive_level,max_depth,min_weight,bvh_quality,seconds,rays,rmse,psnr,mean_abs,max_abs,rel_mse,pareto\n",
    );
    for p in points {
        let st = &p.settings;
        let (th, lv) = st.adaptive.map_or((String::new(), String::new()), |a| {
            (a.threshold.to_string(), a.max_level.to_string())
        });
        let m = &p.metrics;
        let _ = writeln!(
            s,
            "{},{},{th},{lv},{},{},{},{:.6},{},{:.6e},{:.3},{:.6e},{:.6e},{:.6e},{}",
            if st.adaptive.is_some() {
                "adaptive"
            } else {
                "grid"
            },
            st.samples_per_pixel,
            st.max_depth,
            st.min_weight,
            st.bvh_quality.name(),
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
        "| anti-aliasing | max depth | min weight | BVH | time (s) | RMSE | PSNR (dB) |\n|---|---|---|---|---|---|---|\n",
    );
    for p in front {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} | {:.2e} | {:.1} |",
            p.anti_aliasing(),
            p.settings.max_depth,
            p.settings.min_weight,
            p.settings.bvh_quality.name(),
            p.seconds,
            p.metrics.rmse,
            p.metrics.psnr
        );
    }
    s
}

/// A log-log plot of time against RMSE: grid renders as circles, adaptive
/// ones as squares, the Pareto front as a line.
pub fn svg(points: &[SweepPoint], title: &str) -> String {
    let (w, h, left, right, top, bottom) = (720.0, 480.0, 80.0, 20.0, 40.0, 60.0);
    let finite: Vec<&SweepPoint> = points
        .iter()
        .filter(|p| p.metrics.rmse > 0.0 && p.seconds > 0.0)
        .collect();
    let lo_hi = |f: &dyn Fn(&SweepPoint) -> f64| {
        let lo = finite
            .iter()
            .map(|p| f(p))
            .fold(f64::INFINITY, f64::min)
            .log10()
            .floor();
        let hi = finite
            .iter()
            .map(|p| f(p))
            .fold(f64::NEG_INFINITY, f64::max)
            .log10()
            .ceil();
        (lo, if hi > lo { hi } else { lo + 1.0 })
    };
    let (tx0, tx1) = lo_hi(&|p| p.seconds);
    let (ey0, ey1) = lo_hi(&|p| p.metrics.rmse);
    let x = |t: f64| left + (t.log10() - tx0) / (tx1 - tx0) * (w - left - right);
    let y = |e: f64| top + (ey1 - e.log10()) / (ey1 - ey0) * (h - top - bottom);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
        w / 2.0,
        escape(title)
    );
    // Axes with decade ticks.
    let _ = writeln!(
        s,
        r#"<rect x="{left}" y="{top}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        w - left - right,
        h - top - bottom
    );
    let mut d = tx0;
    while d <= tx1 + 1e-9 {
        let px = x(10f64.powf(d));
        let _ = writeln!(
            s,
            r#"<line x1="{px}" y1="{top}" x2="{px}" y2="{}" stroke="gainsboro"/><text x="{px}" y="{}" text-anchor="middle">1e{d}</text>"#,
            h - bottom,
            h - bottom + 16.0
        );
        d += 1.0;
    }
    let mut d = ey0;
    while d <= ey1 + 1e-9 {
        let py = y(10f64.powf(d));
        let _ = writeln!(
            s,
            r#"<line x1="{left}" y1="{py}" x2="{}" y2="{py}" stroke="gainsboro"/><text x="{}" y="{}" text-anchor="end">1e{d}</text>"#,
            w - right,
            left - 6.0,
            py + 4.0
        );
        d += 1.0;
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">wall time per frame (s)</text>"#,
        (left + w - right) / 2.0,
        h - 18.0
    );
    let _ = writeln!(
        s,
        r#"<text x="18" y="{}" text-anchor="middle" transform="rotate(-90 18 {})">RMSE against the reference</text>"#,
        (top + h - bottom) / 2.0,
        (top + h - bottom) / 2.0
    );
    // Pareto front.
    let mut front: Vec<&&SweepPoint> = finite.iter().filter(|p| p.pareto).collect();
    front.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
    let line: Vec<String> = front
        .iter()
        .map(|p| format!("{:.1},{:.1}", x(p.seconds), y(p.metrics.rmse)))
        .collect();
    let _ = writeln!(
        s,
        r#"<polyline points="{}" fill="none" stroke="crimson" stroke-width="2"/>"#,
        line.join(" ")
    );
    for p in &finite {
        let (px, py) = (x(p.seconds), y(p.metrics.rmse));
        let colour = if p.pareto { "crimson" } else { "steelblue" };
        let tip = format!(
            "{}: {:.3} s, RMSE {:.2e}",
            p.knobs(),
            p.seconds,
            p.metrics.rmse
        );
        if p.settings.adaptive.is_some() {
            let _ = writeln!(
                s,
                r#"<rect x="{:.1}" y="{:.1}" width="7" height="7" fill="{colour}" fill-opacity="0.7"><title>{}</title></rect>"#,
                px - 3.5,
                py - 3.5,
                escape(&tip)
            );
        } else {
            let _ = writeln!(
                s,
                r#"<circle cx="{px:.1}" cy="{py:.1}" r="4" fill="{colour}" fill-opacity="0.7"><title>{}</title></circle>"#,
                escape(&tip)
            );
        }
    }
    // Legend.
    let lx = w - right - 190.0;
    let _ = writeln!(
        s,
        r#"<circle cx="{}" cy="{}" r="4" fill="steelblue"/><text x="{}" y="{}">regular k x k grid</text>"#,
        lx,
        top + 16.0,
        lx + 10.0,
        top + 20.0
    );
    let _ = writeln!(
        s,
        r#"<rect x="{}" y="{}" width="7" height="7" fill="steelblue"/><text x="{}" y="{}">adaptive (Whitted 1980)</text>"#,
        lx - 3.5,
        top + 30.5,
        lx + 10.0,
        top + 38.0
    );
    let _ = writeln!(
        s,
        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="crimson" stroke-width="2"/><text x="{}" y="{}">Pareto front</text>"#,
        lx - 6.0,
        top + 52.0,
        lx + 6.0,
        top + 52.0,
        lx + 10.0,
        top + 56.0
    );
    s.push_str("</svg>\n");
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes `text` to `path` through a temporary file and a rename.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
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
    fn grid_covers_every_knob() {
        let g = default_grid(&RenderSettings::default());
        assert_eq!(g.len(), 12 * 2 * 2 * 2);
        assert!(
            g.iter().any(|s| s.adaptive.is_some()) && g.iter().any(|s| s.samples_per_pixel == 64)
        );
        assert!(g.iter().all(|s| s.validate().is_ok()));
    }
}
