//! Emissive surfaces as area lights (CONVENTIONS.md, "Emissive surfaces are
//! area lights"): rendered pixels against closed forms and f64 quadrature
//! computed here, independently of the renderer's own formulas.

mod common;

use std::f64::consts::PI;
use std::path::Path;

use glam::DVec3;
use wavetrace::{parse_scene, render_scene};

/// A one-pixel render of a white Lambert floor (albedo 1, no ambient) at the
/// point straight below a camera at `eye` looking down, with `objects`
/// (RON) added and `light_samples` shadow rays per area light. Returns the
/// pixel's mean radiance and the scene's statistics.
fn floor_pixel(
    eye: (f64, f64, f64),
    objects: &str,
    light_samples: u32,
) -> (f64, wavetrace::render::stats::RenderStats) {
    let text = format!(
        r#"Scene(
        camera: (position: ({}, {}, {}), look_at: ({}, 0.0, {}), up: (0.0, 0.0, 1.0), vfov_deg: 1.0),
        render: (width: 1, height: 1, light_samples: {light_samples}),
        materials: {{
            "white": (albedo: (1.0, 1.0, 1.0), ambient: 0.0),
            "lamp": (diffuse: 0.0, ambient: 0.0, emission: (3.0, 3.0, 3.0)),
            "black": (albedo: (0.0, 0.0, 0.0), ambient: 0.0),
        }},
        objects: [
            (name: "floor", shape: Quad(half_size: (100.0, 100.0)), material: "white"),
            {objects}
        ],
    )"#,
        eye.0, eye.1, eye.2, eye.0, eye.2
    );
    let mut scene = parse_scene(&text, Path::new("area.ron")).unwrap_or_else(|e| panic!("{e}"));
    let frame = render_scene(&mut scene, &|_| {});
    let p = frame.film.get(0, 0);
    assert!(
        p.x == p.y && p.y == p.z,
        "a white light on a white floor is grey: {p}"
    );
    (p.x as f64, frame.stats)
}

const LE: f64 = 3.0;

/// Radiance of the white floor for irradiance `e`: albedo / pi * E.
fn radiance(e: f64) -> f64 {
    e / PI
}

/// pi times the form factor from a point to a parallel a x b rectangle at
/// height c with a corner straight above it (Howell's catalogue).
fn howell_corner(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    0.5 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
}

/// Projected solid angle at `p` (normal `n`) of the downward-facing
/// rectangle [x0, x1] x [z0, z1] at height `h`, of the part of it that
/// `visible` lets through, by f64 midpoint quadrature.
fn quadrature(
    p: DVec3,
    n: DVec3,
    (x0, x1, z0, z1, h): (f64, f64, f64, f64, f64),
    steps: usize,
    visible: impl Fn(DVec3, DVec3) -> bool,
) -> f64 {
    let (dx, dz) = ((x1 - x0) / steps as f64, (z1 - z0) / steps as f64);
    let mut sum = 0.0;
    for i in 0..steps {
        for j in 0..steps {
            let q = DVec3::new(x0 + (i as f64 + 0.5) * dx, h, z0 + (j as f64 + 0.5) * dz);
            let v = q - p;
            let r2 = v.length_squared();
            let w = v / r2.sqrt();
            // The light faces down (-y): its cosine is (-w) . (-y) = w.y.
            let (cos_p, cos_l) = (n.dot(w), w.y);
            if cos_p > 0.0 && cos_l > 0.0 && visible(p, q) {
                sum += cos_p * cos_l / r2 * dx * dz;
            }
        }
    }
    sum
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A downward-facing square lamp of half-size `s` centred at (cx, h, cz).
fn lamp(s: f64, cx: f64, h: f64, cz: f64) -> String {
    format!(
        r#"(name: "lamp", shape: Quad(half_size: ({s}, {s})), material: "lamp",
            transform: (translation: ({cx}, {h}, {cz}), rotation: (180.0, 0.0, 0.0))),"#
    )
}

#[test]
fn unshadowed_points_under_a_square_light_get_the_closed_form_exactly() {
    for (s, h) in [(0.5, 2.0), (1.0, 1.0), (0.05, 3.0)] {
        for samples in [1, 4] {
            let (got, stats) = floor_pixel((0.0, 0.2, 0.0), &lamp(s, 0.0, h, 0.0), samples);
            let e = LE * 4.0 * howell_corner(s, s, h);
            assert!(
                rel(got, radiance(e)) < 1e-5,
                "s {s} h {h} samples {samples}: {got} vs {}",
                radiance(e)
            );
            assert_eq!(stats.area_shadow_occluded, 0);
            assert!(stats.area_shadow_rays >= 1 && stats.area_shadow_rays <= samples as u64);
        }
    }
    // Off-centre: the corner of a 1 x 1 lamp straight above the point.
    let (got, _) = floor_pixel((0.5, 0.2, 0.5), &lamp(0.5, 0.0, 2.0, 0.0), 1);
    assert!(rel(got, radiance(LE * howell_corner(1.0, 1.0, 2.0))) < 1e-5);
}

#[test]
fn a_triangle_light_matches_quadrature() {
    // The triangle (-1, 2, -1), (1, 2, -1), (-1, 2, 1), wound to face down.
    let tri = r#"(name: "tri", shape: Mesh(positions: [(-1.0, 2.0, -1.0), (-1.0, 2.0, 1.0), (1.0, 2.0, -1.0)], indices: [0, 2, 1]), material: "lamp"),"#;
    let p = DVec3::new(0.3, 0.0, 0.2);
    let (got, _) = floor_pixel((p.x, 0.2, p.z), tri, 1);
    // Centroid-rule quadrature on the triangle cut into m^2 similar ones.
    let (v0, e1, e2) = (
        DVec3::new(-1.0, 2.0, -1.0),
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, 2.0),
    );
    let m = 2000;
    let da = 2.0 / (m * m) as f64;
    let mut f = 0.0;
    let mut add = |a: f64, b: f64| {
        let v = v0 + e1 * (a / m as f64) + e2 * (b / m as f64) - p;
        let r2 = v.length_squared();
        let w = v / r2.sqrt();
        f += w.y * w.y / r2 * da;
    };
    for i in 0..m {
        for j in 0..m - i {
            add(i as f64 + 1.0 / 3.0, j as f64 + 1.0 / 3.0);
            if i + j + 1 < m {
                add(i as f64 + 2.0 / 3.0, j as f64 + 2.0 / 3.0);
            }
        }
    }
    assert!(
        rel(got, radiance(LE * f)) < 1e-5,
        "{got} vs {}",
        radiance(LE * f)
    );
    // Wound the other way it faces up, away from the floor: no light.
    let up = tri.replace("[0, 2, 1]", "[0, 1, 2]");
    assert_eq!(floor_pixel((p.x, 0.2, p.z), &up, 4).0, 0.0);
}

#[test]
fn a_light_cut_by_the_horizon_matches_quadrature() {
    // A point on a wall at x = 1 facing -x; the lamp spans x in [0, 2] above,
    // so half of it is behind the wall's plane.
    let text = |samples: u32, lamp_ron: &str| {
        format!(
            r#"Scene(
        camera: (position: (0.5, 0.5, 0.0), look_at: (1.0, 0.5, 0.0), vfov_deg: 1.0),
        render: (width: 1, height: 1, light_samples: {samples}),
        materials: {{
            "white": (albedo: (1.0, 1.0, 1.0), ambient: 0.0),
            "lamp": (diffuse: 0.0, ambient: 0.0, emission: (3.0, 3.0, 3.0)),
        }},
        objects: [
            (name: "wall", shape: Quad(half_size: (1.0, 1.0)), material: "white",
                transform: (translation: (1.0, 0.5, 0.0), rotation: (0.0, 0.0, 90.0))),
            {lamp_ron}
        ],
    )"#
        )
    };
    let p = DVec3::new(1.0, 0.5, 0.0);
    let f = quadrature(p, DVec3::NEG_X, (0.0, 2.0, -1.0, 1.0, 2.0), 4000, |_, _| {
        true
    });
    // The lamp as one quad, and as a 40 x 40 grid whose flat patches the
    // horizon cuts (so they are summed triangle by triangle there).
    let quad = lamp(1.0, 1.0, 2.0, 0.0);
    let grid = grid_lamp((0.0, 2.0, -1.0, 1.0, 2.0), 40, 40);
    for (samples, lamp_ron) in [(1, &quad), (9, &quad), (4, &grid)] {
        let mut scene = parse_scene(&text(samples, lamp_ron), Path::new("wall.ron")).unwrap();
        let got = render_scene(&mut scene, &|_| {}).film.get(0, 0).x as f64;
        assert!(
            rel(got, radiance(LE * f)) < 2e-5,
            "{got} vs {}",
            radiance(LE * f)
        );
    }
}

#[test]
fn a_sphere_light_matches_the_cap_formula_across_the_horizon() {
    let ball = |x: f64, y: f64| {
        format!(
            r#"(name: "ball", shape: Sphere(radius: 0.5), material: "lamp", transform: (translation: ({x}, {y}, 0.0))),"#
        )
    };
    // Wholly above the horizon: E = pi Le (r / d)^2 cos(beta).
    let c = DVec3::new(1.0, 2.0, 0.0);
    let (got, _) = floor_pixel((0.0, 0.1, 0.0), &ball(c.x, c.y), 1);
    let d = c.length();
    let e = PI * LE * (0.5 / d).powi(2) * (c.y / d);
    assert!(rel(got, radiance(e)) < 1e-5, "{got} vs {}", radiance(e));
    // Cut by the horizon: centre 0.3 above the floor's plane, 3 away.
    let c = DVec3::new(3.0, 0.3, 0.0);
    let (got, _) = floor_pixel((0.0, 0.1, 0.0), &ball(c.x, c.y), 4);
    // f64 quadrature over the sphere's cone of directions.
    let (dist, r) = (c.length(), 0.5);
    let axis = c / dist;
    let cos_max = (1.0 - r * r / (dist * dist)).sqrt();
    let u = axis.cross(DVec3::Z).normalize();
    let w = axis.cross(u);
    let steps = 3000;
    let mut sum = 0.0;
    for i in 0..steps {
        let ct = 1.0 - (1.0 - cos_max) * (i as f64 + 0.5) / steps as f64;
        let st = (1.0 - ct * ct).sqrt();
        for j in 0..steps {
            let phi = 2.0 * PI * (j as f64 + 0.5) / steps as f64;
            sum += (axis * ct + (u * phi.cos() + w * phi.sin()) * st)
                .y
                .max(0.0);
        }
    }
    let f = sum * 2.0 * PI * (1.0 - cos_max) / (steps * steps) as f64;
    assert!(
        rel(got, radiance(LE * f)) < 1e-4,
        "{got} vs {}",
        radiance(LE * f)
    );
}

#[test]
fn full_shadow_is_exactly_dark_and_a_penumbra_converges_to_quadrature() {
    // A black square occluder of half-size 0.3 at height 1 under a lamp of
    // half-size 0.5 at height 2.
    let occluder = r#"(name: "occluder", shape: Quad(half_size: (0.3, 0.3)), material: "black",
        transform: (translation: (0.0, 1.0, 0.0))),"#;
    let scene = format!("{}{occluder}", lamp(0.5, 0.0, 2.0, 0.0));
    // Straight below, the occluder hides the whole lamp (its shadow's
    // umbra reaches 0.1 from the centre at the floor).
    for samples in [1, 16] {
        let (got, stats) = floor_pixel((0.0, 0.2, 0.0), &scene, samples);
        assert_eq!(got, 0.0);
        assert_eq!(stats.area_shadow_occluded, stats.area_shadow_rays);
    }
    // Penumbra points: compare with the quadrature of the visible part.
    let blocked = |p: DVec3, q: DVec3| {
        let t = (1.0 - p.y) / (q.y - p.y);
        let x = p + (q - p) * t;
        !(x.x.abs() < 0.3 && x.z.abs() < 0.3)
    };
    let points = [0.35, 0.45, 0.55, 0.62, 0.7];
    let exact: Vec<f64> = points
        .iter()
        .map(|&x| {
            let p = DVec3::new(x, 0.0, 0.07);
            radiance(LE * quadrature(p, DVec3::Y, (-0.5, 0.5, -0.5, 0.5, 2.0), 2000, blocked))
        })
        .collect();
    let rms = |samples: u32| {
        let mut sum = 0.0;
        for (&x, &e) in points.iter().zip(&exact) {
            let (got, _) = floor_pixel((x, 0.2, 0.07), &scene, samples);
            sum += ((got - e) / e).powi(2);
        }
        (sum / points.len() as f64).sqrt()
    };
    let (e1, e16, e256, e4096) = (rms(1), rms(16), rms(256), rms(4096));
    // Stratified visibility: the error falls at least as 1 / sqrt(n) (a
    // factor 4 per 16 times the samples would be 1 / sqrt(n) exactly; half
    // that is asked), to a fraction of a percent.
    assert!(
        e16 < e1 / 2.0 && e256 < e16 / 2.0 && e4096 < e256 / 2.0,
        "{e1} {e16} {e256} {e4096}"
    );
    assert!(e4096 < 0.005, "{e4096}");
}

#[test]
fn a_lamp_filling_the_hemisphere_gives_albedo_times_le_times_its_fraction() {
    // A 2000 x 2000 lamp 1 above: all but a sliver near the horizon.
    let (got, _) = floor_pixel((0.0, 0.5, 0.0), &lamp(1000.0, 0.0, 1.0, 0.0), 1);
    let fraction = 4.0 * howell_corner(1000.0, 1000.0, 1.0) / PI;
    assert!(fraction > 0.999);
    assert!(
        rel(got, 1.0 * LE * fraction) < 1e-5,
        "{got} vs {}",
        LE * fraction
    );
}

#[test]
fn the_back_of_a_quad_light_and_the_inside_of_a_sphere_light_emit_nothing() {
    // Facing up, the lamp lights the sky, not the floor.
    let up = r#"(name: "lamp", shape: Quad(half_size: (0.5, 0.5)), material: "lamp",
        transform: (translation: (0.0, 2.0, 0.0))),"#;
    let (got, stats) = floor_pixel((0.0, 0.2, 0.0), up, 4);
    assert_eq!(got, 0.0);
    assert_eq!(stats.area_shadow_rays, 0);
    // Inside a glowing sphere (the camera too).
    let ball = r#"(name: "ball", shape: Sphere(radius: 5.0), material: "lamp"),"#;
    let (got, stats) = floor_pixel((0.0, 0.2, 0.0), ball, 4);
    assert_eq!(got, 0.0);
    assert_eq!(stats.area_shadow_rays, 0);
}

#[test]
fn area_lights_are_bit_identical_across_threads_and_match_the_recursive_integrator() {
    let render_with = |threads: usize, reference: bool| {
        let mut scene = common::scene("cornell.ron");
        scene.settings.width = 96;
        scene.settings.height = 96;
        scene.settings.light_samples = 4;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            if reference {
                wavetrace::render_scene_reference(&mut scene, &|_| {})
            } else {
                render_scene(&mut scene, &|_| {})
            }
        })
    };
    let a = render_with(1, false);
    let b = render_with(2, false);
    assert_eq!(common::film_bits(&a.film), common::film_bits(&b.film));
    assert_eq!(a.stats, b.stats);
    assert!(a.stats.area_shadow_rays > 0 && a.stats.area_shadow_occluded > 0);
    // The same samples, summed depth-first: equal to rounding.
    let r = render_with(2, true);
    let worst = a
        .film
        .pixels
        .iter()
        .zip(&r.film.pixels)
        .map(|(p, q)| (*p - *q).abs().max_element() / q.max_element().max(1e-3))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn transmissive_shadows_are_opt_in_and_tinted_by_kt() {
    // A thin glass slab (two quads facing out) between lamp and floor.
    let slab = r#"
        (name: "top", shape: Quad(half_size: (3.0, 3.0)), material: "tinted", transform: (translation: (0.0, 1.01, 0.0))),
        (name: "bottom", shape: Quad(half_size: (3.0, 3.0)), material: "tinted",
            transform: (translation: (0.0, 0.99, 0.0), rotation: (180.0, 0.0, 0.0))),"#;
    let text = |shadows: &str| {
        format!(
            r#"Scene(
        camera: (position: (0.0, 0.2, 0.0), look_at: (0.0, 0.0, 0.0), up: (0.0, 0.0, 1.0), vfov_deg: 1.0),
        render: (width: 1, height: 1, light_samples: 1),
        {shadows}
        materials: {{
            "white": (albedo: (1.0, 1.0, 1.0), ambient: 0.0),
            "tinted": (diffuse: 0.0, ambient: 0.0, transmit: (0.5, 0.8, 1.0), ior: 1.5),
        }},
        lights: [ Point(position: (0.0, 2.0, 0.0), intensity: (4.0, 4.0, 4.0)) ],
        objects: [
            (name: "floor", shape: Quad(half_size: (100.0, 100.0)), material: "white"),
            {slab}
        ],
    )"#
        )
    };
    let render = |t: &str| {
        let mut scene = parse_scene(t, Path::new("slab.ron")).unwrap_or_else(|e| panic!("{e}"));
        render_scene(&mut scene, &|_| {}).film.get(0, 0)
    };
    // Opaque by default.
    assert_eq!(render(&text("")), glam::Vec3::ZERO);
    assert_eq!(render(&text("shadows: Opaque,")), glam::Vec3::ZERO);
    // Transmissive: I / r^2 / pi times kt twice (no Fresnel: kt is the tint).
    let got = render(&text("shadows: Transmissive,"));
    let base = 4.0 / 4.0 / std::f32::consts::PI;
    let expected = glam::Vec3::new(0.25, 0.64, 1.0) * base;
    assert!(
        (got - expected).abs().max_element() < 1e-6 * base,
        "{got} vs {expected}"
    );
    // With Fresnel: (1 - F)^2 at normal incidence, F = ((n - 1) / (n + 1))^2.
    let fresnel = text("shadows: Transmissive,").replace("ior: 1.5)", "ior: 1.5, fresnel: true)");
    let got = render(&fresnel);
    let f = (0.5f32 / 2.5).powi(2);
    let expected = glam::Vec3::new(0.25, 0.64, 1.0) * (1.0 - f).powi(2) * base;
    assert!(
        (got - expected).abs().max_element() < 1e-5 * base,
        "{got} vs {expected}"
    );
}

/// A downward-facing lamp over [x0, x1] x [z0, z1] at height h as an
/// nx x nz grid of cells, two triangles each.
fn grid_lamp((x0, x1, z0, z1, h): (f64, f64, f64, f64, f64), nx: usize, nz: usize) -> String {
    let mut positions = String::new();
    for j in 0..=nz {
        for i in 0..=nx {
            let x = x0 + (x1 - x0) * i as f64 / nx as f64;
            let z = z0 + (z1 - z0) * j as f64 / nz as f64;
            positions += &format!("({x}, {h}, {z}),");
        }
    }
    let mut indices = String::new();
    let v = |i: usize, j: usize| j * (nx + 1) + i;
    for j in 0..nz {
        for i in 0..nx {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            indices += &format!("{a},{b},{c},{a},{c},{d},");
        }
    }
    format!(
        r#"(name: "lamp", shape: Mesh(positions: [{positions}], indices: [{indices}]), material: "lamp"),"#
    )
}

#[test]
fn a_10000_triangle_lamp_costs_its_samples_not_its_triangles() {
    // One 1 x 1 lamp as a quad, and as a 50 x 100 grid of 10,000 triangles:
    // the same light, so the same exact term, and the same shadow rays.
    let mesh = grid_lamp((-0.5, 0.5, -0.5, 0.5, 2.0), 50, 100);
    let render = |lamp: &str| {
        let text = format!(
            r#"Scene(
            camera: (position: (0.0, 1.5, -3.0), look_at: (0.0, 0.0, 0.0)),
            render: (width: 40, height: 30, light_samples: 4),
            materials: {{
                "white": (albedo: (1.0, 1.0, 1.0), ambient: 0.0),
                "lamp": (diffuse: 0.0, ambient: 0.0, emission: (3.0, 3.0, 3.0)),
            }},
            objects: [
                (name: "floor", shape: Quad(half_size: (3.0, 3.0)), material: "white"),
                {lamp}
            ],
        )"#
        );
        let mut scene =
            parse_scene(&text, Path::new("lamps.ron")).unwrap_or_else(|e| panic!("{e}"));
        render_scene(&mut scene, &|_| {})
    };
    let quad = render(&lamp(0.5, 0.0, 2.0, 0.0));
    let grid = render(&mesh);
    assert_eq!(grid.stats.area_shadow_rays, quad.stats.area_shadow_rays);
    assert!(quad.stats.area_shadow_rays <= 4 * 40 * 30);
    // Nothing shadows the floor: both are the exact term, to rounding.
    for (a, b) in quad.film.pixels.iter().zip(&grid.film.pixels) {
        assert!(
            (*a - *b).abs().max_element() <= 1e-5 * a.max_element().max(1e-3),
            "{a} vs {b}"
        );
    }
}

#[test]
fn the_area_sampling_baseline_converges_to_the_exact_term() {
    // The benchmark's baseline must estimate the same light: under a square
    // lamp and a sphere lamp, unshadowed, at many samples.
    for lamp_ron in [
        lamp(0.5, 0.0, 2.0, 0.0),
        r#"(name: "ball", shape: Sphere(radius: 0.5), material: "lamp", transform: (translation: (1.0, 2.0, 0.0))),"#.to_string(),
    ] {
        let text = format!(
            r#"Scene(
            camera: (position: (0.0, 0.2, 0.0), look_at: (0.0, 0.0, 0.0), up: (0.0, 0.0, 1.0), vfov_deg: 1.0),
            render: (width: 1, height: 1, light_samples: 4096),
            materials: {{
                "white": (albedo: (1.0, 1.0, 1.0), ambient: 0.0),
                "lamp": (diffuse: 0.0, ambient: 0.0, emission: (3.0, 3.0, 3.0)),
            }},
            objects: [ (name: "floor", shape: Quad(half_size: (100.0, 100.0)), material: "white"), {lamp_ron} ],
        )"#
        );
        let mut scene = parse_scene(&text, Path::new("baseline.ron")).unwrap();
        let mut rs = common::extract(&mut scene);
        let settings = scene.settings;
        let exact = wavetrace::render::render_frame(&rs, &settings, &|_| {}).0.get(0, 0).x;
        rs.area_lights.estimator = wavetrace::render::scene::AreaEstimator::AreaSampling;
        let (film, stats) = wavetrace::render::render_frame(&rs, &settings, &|_| {});
        let plain = film.get(0, 0).x;
        assert!(stats.area_shadow_rays > 0);
        assert!(((plain - exact) / exact).abs() < 0.01, "{plain} vs {exact}");
    }
}
