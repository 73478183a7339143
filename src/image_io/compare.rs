//! Image error metrics, and a false-colour error image with a legend.

use glam::Vec3;

use crate::render::film::Film;

/// Errors of `a` against the reference `b`, over every channel of every
/// pixel unless noted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    pub rmse: f64,
    /// `10 log10(1 / MSE)`: peak 1, the white of a PNG; infinite for equal images.
    pub psnr: f64,
    pub mean_abs: f64,
    pub max_abs: f64,
    /// `mean((a - b)^2 / (b^2 + 0.01))` (Rousselle et al. 2011).
    pub rel_mse: f64,
    /// Share of pixels whose largest channel error exceeds the tolerance.
    pub over_tolerance: f64,
    pub tolerance: f64,
}

impl std::fmt::Display for Metrics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "rmse          {:.6e}", self.rmse)?;
        writeln!(f, "psnr          {:.3} dB (peak 1)", self.psnr)?;
        writeln!(f, "mean abs      {:.6e}", self.mean_abs)?;
        writeln!(f, "max abs       {:.6e}", self.max_abs)?;
        writeln!(f, "relative mse  {:.6e}", self.rel_mse)?;
        write!(
            f,
            "over {:.3e}   {:.4}% of pixels",
            self.tolerance,
            self.over_tolerance * 100.0
        )
    }
}

/// The per-pixel error the diff image and `over_tolerance` use: the largest
/// absolute channel difference.
#[inline]
pub fn pixel_error(a: Vec3, b: Vec3) -> f32 {
    (a - b).abs().max_element()
}

/// Compares two films of the same size; `Err` names the sizes otherwise.
pub fn compare(a: &Film, b: &Film, tolerance: f64) -> Result<Metrics, String> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!(
            "images differ in size: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        ));
    }
    let n = a.pixels.len();
    if n == 0 {
        return Err("images are empty".into());
    }
    let (mut sq, mut abs, mut max, mut rel, mut over) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let (x, y) = (pa[c] as f64, pb[c] as f64);
            let e = x - y;
            sq += e * e;
            abs += e.abs();
            max = max.max(e.abs());
            rel += e * e / (y * y + 0.01);
        }
        if pixel_error(*pa, *pb) as f64 > tolerance {
            over += 1;
        }
    }
    let samples = (3 * n) as f64;
    let mse = sq / samples;
    Ok(Metrics {
        rmse: mse.sqrt(),
        psnr: if mse > 0.0 {
            10.0 * (1.0 / mse).log10()
        } else {
            f64::INFINITY
        },
        mean_abs: abs / samples,
        max_abs: max,
        rel_mse: rel / samples,
        over_tolerance: over as f64 / n as f64,
        tolerance,
    })
}

/// The colour map of the diff image: black (0) through blue, magenta and
/// orange to white (1).
pub fn false_colour(x: f32) -> Vec3 {
    const STOPS: [(f32, [f32; 3]); 5] = [
        (0.0, [0.0, 0.0, 0.0]),
        (0.25, [0.1, 0.1, 0.8]),
        (0.5, [0.8, 0.1, 0.6]),
        (0.75, [1.0, 0.6, 0.0]),
        (1.0, [1.0, 1.0, 1.0]),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        1.0
    };
    for w in STOPS.windows(2) {
        let ((x0, c0), (x1, c1)) = (w[0], w[1]);
        if x <= x1 {
            let t = (x - x0) / (x1 - x0);
            return Vec3::from(c0).lerp(Vec3::from(c1), t);
        }
    }
    Vec3::ONE
}

/// 3x5 bitmap glyphs for the legend's numbers.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        'e' => [0, 7, 7, 4, 7],
        _ => [0, 0, 0, 0, 0],
    }
}

fn draw_text(film: &mut Film, x0: u32, y0: u32, text: &str, scale: u32) {
    let mut x = x0;
    for c in text.chars() {
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let (px, py) = (x + col * scale + dx, y0 + row as u32 * scale + dy);
                            if px < film.width && py < film.height {
                                film.set(px, py, Vec3::ONE);
                            }
                        }
                    }
                }
            }
        }
        x += 4 * scale;
    }
}

/// How the diff image maps errors to colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DiffScale {
    /// 0 to the top error, linearly.
    #[default]
    Linear,
    /// Four decades below the top error to the top, logarithmically, so
    /// small errors show beside large ones; below that, black.
    Log,
}

/// Decades the logarithmic diff scale spans.
pub const LOG_DECADES: f32 = 4.0;

/// Where error `e` falls on the map, 0 to 1, for top error `top`.
pub fn map_error(e: f32, top: f32, scale: DiffScale) -> f32 {
    match scale {
        DiffScale::Linear => e / top,
        DiffScale::Log if e <= 0.0 => 0.0,
        DiffScale::Log => ((e / top).log10() / LOG_DECADES + 1.0).clamp(0.0, 1.0),
    }
}

/// A false-colour image of the per-pixel error of `a` against `b`, mapped
/// from 0 to `scale` (the largest error when `None`), above a colour bar
/// labelled with 0 and the scale. Linear values; write it as PNG.
pub fn diff_image(a: &Film, b: &Film, scale: Option<f32>) -> Film {
    diff_image_scaled(a, b, scale, DiffScale::Linear)
}

/// [`diff_image`] on a linear or logarithmic scale; the log bar is labelled
/// with its bottom (top / 10^4) and top.
pub fn diff_image_scaled(a: &Film, b: &Film, scale: Option<f32>, map: DiffScale) -> Film {
    let errors: Vec<f32> = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(x, y)| pixel_error(*x, *y))
        .collect();
    let top = scale
        .unwrap_or_else(|| errors.iter().copied().fold(0.0, f32::max))
        .max(f32::MIN_POSITIVE);
    let legend = 24u32;
    let mut out = Film::new(a.width, a.height + legend);
    // The film is written through the sRGB curve: store linear values that
    // encode to the map's colours.
    let to_linear = |c: Vec3| Vec3::from(c.to_array().map(crate::color::srgb_decode));
    for y in 0..a.height {
        for x in 0..a.width {
            let e = errors[(y * a.width + x) as usize];
            out.set(x, y, to_linear(false_colour(map_error(e, top, map))));
        }
    }
    let bar_w = a.width.saturating_sub(8).max(1);
    for y in a.height + 2..a.height + 10 {
        for x in 0..bar_w {
            out.set(
                4 + x.min(a.width - 5),
                y,
                to_linear(false_colour(x as f32 / bar_w as f32)),
            );
        }
    }
    let label = format!("{top:.2e}");
    let bottom = match map {
        DiffScale::Linear => "0".to_string(),
        DiffScale::Log => format!("{:.2e}", top / 10f32.powf(LOG_DECADES)),
    };
    draw_text(&mut out, 4, a.height + 12, &bottom, 2);
    let label_w = label.len() as u32 * 8;
    draw_text(
        &mut out,
        a.width.saturating_sub(label_w + 4),
        a.height + 12,
        &label,
        2,
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn film(pixels: &[[f32; 3]], w: u32) -> Film {
        Film {
            width: w,
            height: pixels.len() as u32 / w,
            pixels: pixels.iter().map(|&p| Vec3::from(p)).collect(),
        }
    }

    #[test]
    fn metrics_match_hand_computed_values() {
        // Two pixels; errors per channel: (0.1, 0, 0) and (0, -0.2, 0.2).
        let a = film(&[[0.6, 0.5, 0.5], [0.0, 0.3, 1.2]], 2);
        let b = film(&[[0.5, 0.5, 0.5], [0.0, 0.5, 1.0]], 2);
        let m = compare(&a, &b, 0.15).unwrap();
        // Squared errors: 0.01, 0.04, 0.04 over 6 channels -> MSE 0.015.
        assert!((m.rmse - 0.015f64.sqrt()).abs() < 1e-7);
        assert!((m.psnr - 10.0 * (1.0 / 0.015f64).log10()).abs() < 1e-5);
        assert!((m.mean_abs - 0.5 / 6.0).abs() < 1e-7);
        assert!((m.max_abs - 0.2).abs() < 1e-6);
        // rel: 0.01/(0.25+0.01) + 0.04/(0.25+0.01) + 0.04/(1+0.01), over 6.
        let rel = (0.01 / 0.26 + 0.04 / 0.26 + 0.04 / 1.01) / 6.0;
        assert!((m.rel_mse - rel).abs() < 1e-6);
        // Only the second pixel's largest error (0.2) exceeds 0.15.
        assert_eq!(m.over_tolerance, 0.5);
    }

    #[test]
    fn identical_images_have_infinite_psnr_and_size_mismatch_is_an_error() {
        let a = film(&[[0.1, 0.2, 0.3]; 4], 2);
        let m = compare(&a, &a, 0.0).unwrap();
        assert_eq!((m.rmse, m.max_abs, m.over_tolerance), (0.0, 0.0, 0.0));
        assert!(m.psnr.is_infinite());
        let b = film(&[[0.1, 0.2, 0.3]; 4], 4);
        assert!(compare(&a, &b, 0.0).unwrap_err().contains("2x2 and 4x1"));
    }

    #[test]
    fn diff_image_maps_error_to_colour_with_a_legend() {
        let a = film(&[[0.0; 3], [1.0, 0.0, 0.0]], 2);
        let b = film(&[[0.0; 3], [0.0; 3]], 2);
        let d = diff_image(&a, &b, None);
        assert_eq!((d.width, d.height), (2, 1 + 24));
        assert_eq!(d.get(0, 0), Vec3::ZERO); // no error: black
        assert!((d.get(1, 0) - Vec3::ONE).abs().max_element() < 1e-5); // the largest: white
        assert_eq!(false_colour(0.5), Vec3::new(0.8, 0.1, 0.6));
    }

    #[test]
    fn the_log_scale_spans_four_decades_below_the_top() {
        assert_eq!(map_error(2.0, 2.0, DiffScale::Log), 1.0);
        assert!((map_error(0.02, 2.0, DiffScale::Log) - 0.5).abs() < 1e-6);
        assert_eq!(map_error(2e-4, 2.0, DiffScale::Log), 0.0);
        assert_eq!(map_error(1e-9, 2.0, DiffScale::Log), 0.0);
        assert_eq!(map_error(0.0, 2.0, DiffScale::Log), 0.0);
        assert!((map_error(0.5, 2.0, DiffScale::Linear) - 0.25).abs() < 1e-7);
        // An error 100 times below the top: nearly black on the linear
        // scale, the middle of the map (magenta) on the log scale.
        let a = film(&[[0.01, 0.0, 0.0], [1.0, 0.0, 0.0]], 2);
        let b = film(&[[0.0; 3], [0.0; 3]], 2);
        let to_linear = |c: Vec3| Vec3::from(c.to_array().map(crate::color::srgb_decode));
        let lin = diff_image_scaled(&a, &b, None, DiffScale::Linear).get(0, 0);
        let log = diff_image_scaled(&a, &b, None, DiffScale::Log).get(0, 0);
        assert!(lin.max_element() < 0.01, "{lin}");
        assert!(
            (log - to_linear(false_colour(0.5))).abs().max_element() < 1e-6,
            "{log}"
        );
    }
}
