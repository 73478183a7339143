//! The sweep's plot: time against error on log-log axes, as SVG.

use std::fmt::Write as _;

use super::SweepPoint;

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
    // Labels: each Pareto point's knobs beside it (every point keeps its
    // full description as a tooltip), alternating above and below the
    // front so neighbours do not overlap.
    for (i, p) in front.iter().enumerate() {
        let (px, py) = (x(p.seconds), y(p.metrics.rmse));
        let dy = if i % 2 == 0 { -8.0 } else { 16.0 };
        let _ = writeln!(
            s,
            r#"<text class="label" x="{:.1}" y="{:.1}" font-size="10" fill="crimson">{}</text>"#,
            px + 6.0,
            py + dy,
            escape(&p.knobs())
        );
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
