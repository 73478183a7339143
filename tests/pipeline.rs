//! The whole pipeline against independent answers: a hand-computed pixel,
//! the recursive reference integrator, thread-count determinism, and the
//! frame plan's skipping.

mod common;

use glam::{DVec3, Vec3};
use wavetrace::render::reference::render_recursive;
use wavetrace::render::render_frame;
use wavetrace::systems::FrameSystems;
use wavetrace::{parse_scene, render_scene};

/// f64 ray/sphere test: nearest positive t.
fn sphere_t(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    [-b - s, -b + s].into_iter().find(|&t| t > 1e-9)
}

#[test]
fn lit_ground_pixel_equals_lambert_by_hand() {
    let mut scene = common::scene("whitted.ron");
    let frame = render_scene(&mut scene, &|_| {});
    let (w, h) = (640.0f64, 480.0f64);

    // CONVENTIONS' camera, in f64.
    let pos = DVec3::new(0.0, 1.6, -5.0);
    let f = (DVec3::new(0.0, 0.9, 0.0) - pos).normalize();
    let r = f.cross(DVec3::Y).normalize();
    let u = r.cross(f);
    let tan = 20f64.to_radians().tan();
    let l = DVec3::new(-0.4, 1.0, -0.6).normalize();
    let spheres = [
        (DVec3::new(-0.9, 1.0, 1.2), 1.0),
        (DVec3::new(0.8, 0.75, -0.6), 0.75),
    ];

    let mut checked = 0;
    for py in (250..480).step_by(23) {
        for px in (3..640).step_by(37) {
            let s = (px as f64 + 0.5) / w;
            let t = (py as f64 + 0.5) / h;
            let d =
                (f + (2.0 * s - 1.0) * tan * (w / h) * r + (1.0 - 2.0 * t) * tan * u).normalize();
            let tg = -pos.y / d.y;
            if tg <= 0.0 {
                continue;
            }
            let p = pos + tg * d;
            let blocked_view = spheres
                .iter()
                .any(|&(c, rad)| sphere_t(pos, d, c, rad).is_some_and(|ts| ts < tg));
            let shadowed = spheres
                .iter()
                .any(|&(c, rad)| sphere_t(p, l, c, rad).is_some());
            // Stay a safe distance from checker edges and the square's rim.
            let near_edge = |v: f64| (v - v.round()).abs() < 0.02;
            if blocked_view
                || shadowed
                || near_edge(p.x)
                || near_edge(p.z)
                || p.x.abs() > 20.0
                || p.z.abs() > 20.0
            {
                continue;
            }
            let even = (p.x.floor() + p.z.floor()) as i64 % 2 == 0;
            let albedo = if even {
                DVec3::new(0.75, 0.08, 0.05)
            } else {
                DVec3::new(0.85, 0.75, 0.10)
            };
            let expected = albedo / std::f64::consts::PI * 3.0 * l.y; // n = +y
            let got = frame.film.get(px, py).as_dvec3();
            assert!(
                (got - expected).abs().max_element() < 1e-5,
                "pixel ({px}, {py}): {got} vs {expected}"
            );
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} pixels checked");
}

#[test]
fn waves_match_recursive_reference_on_every_scene() {
    let files = common::scenes_dir_files();
    assert!(files.len() >= 4, "{files:?}");
    for file in files {
        let mut scene = wavetrace::load_scene(&file).unwrap();
        scene.settings.width = 96;
        scene.settings.height = 72;
        scene.settings.samples_per_pixel = 4;
        let rs = common::extract(&mut scene);
        let (waves, _) = render_frame(&rs, &scene.settings, &|_| {});
        let (recursive, _) = render_recursive(&rs, &scene.settings, &|_| {});
        let max = waves
            .pixels
            .iter()
            .zip(&recursive.pixels)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0f32, f32::max);
        assert!(max < 1e-5, "{}: max difference {max}", file.display());
        // And the image is not trivially black.
        assert!(
            waves.pixels.iter().any(|p| p.max_element() > 0.05),
            "{}",
            file.display()
        );
    }
}

/// The wave loop's plain build of shading (without the paths for blended
/// surfaces, textured emitters and area lights) gives the full build's
/// bits and statistics on every shipped scene that qualifies; the Cornell
/// box, lit by its emissive panel, and a blended material do not qualify.
#[test]
fn plain_shading_gives_the_full_builds_bits_where_it_applies() {
    use wavetrace::material::{AlphaMode, Material};
    use wavetrace::render::scene::{AreaLights, plain_shading};
    let mut plain = Vec::new();
    for file in common::scenes_dir_files() {
        let mut scene = wavetrace::load_scene(&file).unwrap();
        scene.settings.width = 64;
        scene.settings.height = 48;
        scene.settings.samples_per_pixel = 4;
        let mut rs = common::extract(&mut scene);
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        if !rs.plain_shading {
            assert_eq!(
                name, "cornell.ron",
                "only the Cornell box needs the full build"
            );
            assert!(!rs.area_lights.lights.is_empty());
            continue;
        }
        let (a, stats_a) = render_frame(&rs, &scene.settings, &|_| {});
        rs.plain_shading = false;
        let (b, stats_b) = render_frame(&rs, &scene.settings, &|_| {});
        assert_eq!(common::film_bits(&a), common::film_bits(&b), "{name}");
        assert_eq!(stats_a, stats_b, "{name}");
        plain.push(name);
    }
    for name in ["whitted.ron", "glass_floor.ron", "spotlight.ron"] {
        assert!(plain.iter().any(|p| p == name), "{name}: {plain:?}");
    }
    let opaque = Material::default();
    let blended = Material {
        alpha_mode: AlphaMode::Blend,
        ..Material::default()
    };
    let none = AreaLights::default();
    assert!(plain_shading(std::slice::from_ref(&opaque), &none));
    assert!(!plain_shading(&[opaque, blended], &none));
}

/// Hits shaded eight at a time (`render::shade8`) get, lane by lane, what
/// `surface` and `shade` give each one, bit for bit: the same local terms,
/// shadow queries (in light order), skipped-light counts and secondary rays.
/// On every shipped scene whose frames shade in lanes, and on a generated
/// scene (glass and mirror spheres, a checkered quad, a plane, a
/// directional and a point light) far from the world's origin at scales
/// from 1e-4 to 1e4, for rays from random points toward each instance that
/// lanes shade, and for the reflected and refracted rays those spawn, to
/// depth 8 (inside glass, grazing, under total internal reflection);
/// partial groups included.
#[test]
fn hits_shaded_in_lanes_are_the_one_hit_shading_bit_for_bit() {
    use common::TestShape;
    use glam::Vec3A;
    use wavetrace::geom::simd::Baseline;
    use wavetrace::light::Light;
    use wavetrace::material::{Albedo, Material};
    use wavetrace::render::emitters::AreaScratch;
    use wavetrace::render::scene::InstanceShape;
    use wavetrace::render::shade::{Secondary, ShadowQuery, Spawned, shade};
    use wavetrace::render::shade8::{LANES, Shaded8, frame_shades_in_lanes, lane_material, shade8};
    use wavetrace::render::stats::RenderStats;
    use wavetrace::render::surface::surface;
    use wavetrace::render::trace::{Hit, intersect};
    use wavetrace::scene::components::Shape;

    /// Everything a hit's shading hands on, as bits.
    #[derive(Debug, Default, PartialEq)]
    struct Handed {
        local: [u32; 3],
        queries: Vec<[u32; 10]>,
        spawns: Vec<(Spawned, [u32; 9])>,
        stats: RenderStats,
    }
    let b3 = |v: [f32; 3]| v.map(f32::to_bits);
    let query = |q: ShadowQuery| {
        let mut bits = [0u32; 10];
        bits[..3].copy_from_slice(&b3(q.origin.to_array()));
        bits[3..6].copy_from_slice(&b3(q.dir.to_array()));
        bits[6] = q.t_max.to_bits();
        bits[7..].copy_from_slice(&b3(q.contribution.to_array()));
        assert!(!q.area);
        bits
    };
    let secondary = |r: &Secondary| {
        let mut bits = [0u32; 9];
        bits[..3].copy_from_slice(&b3(r.origin.to_array()));
        bits[3..6].copy_from_slice(&b3(r.dir.to_array()));
        bits[6..].copy_from_slice(&b3(r.weight.to_array()));
        bits
    };

    // The shipped scenes, then a glass sphere, a mirror sphere, a checkered
    // quad and a plane under a directional and a point light, far from the
    // world's origin, at scales from 1e-4 to 1e4 (each with its scale).
    let mut frames = Vec::new();
    for file in common::scenes_dir_files() {
        let mut scene = wavetrace::load_scene(&file).unwrap();
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        frames.push((name, common::extract(&mut scene), 1.0));
    }
    for scale in [1e-4, 1e-2, 1.0, 1e2, 1e4] {
        let at = |x: f64, y: f64, z: f64| {
            DVec3::new(3e3, -2e3, 7e3) * scale + DVec3::new(x, y, z) * scale
        };
        let glass = Material {
            diffuse: 0.0,
            transmit: Vec3::ONE,
            ior: 1.5,
            fresnel: true,
            ..Material::default()
        };
        let mirror = Material {
            diffuse: 0.2,
            reflect: Vec3::splat(0.7),
            ..Material::default()
        };
        let checker = Material {
            albedo: Albedo::Checker {
                size: scale,
                a: Vec3::new(0.8, 0.1, 0.1),
                b: Vec3::new(0.9, 0.8, 0.2),
            },
            ..Material::default()
        };
        let sphere = |radius: f64| {
            TestShape::Analytic(Shape::Sphere {
                radius: radius as f32,
            })
        };
        let mut scene = common::build_scene(
            common::camera_at(at(0.0, 1.6, -5.0), at(0.0, 0.9, 0.0)),
            Vec3::new(0.05, 0.1, 0.3),
            &[
                Light::Directional {
                    direction: DVec3::new(0.4, -1.0, 0.6).normalize(),
                    irradiance: Vec3::splat(3.0),
                },
                Light::Point {
                    position: at(2.0, 4.0, -2.0),
                    intensity: Vec3::splat((20.0 * scale * scale) as f32),
                },
            ],
            vec![
                (
                    sphere(0.75 * scale),
                    common::translated(at(0.8, 0.75, -0.6)),
                    glass,
                ),
                (
                    sphere(scale),
                    common::translated(at(-0.9, 1.0, 1.2)),
                    mirror,
                ),
                (
                    TestShape::Analytic(Shape::Quad {
                        half_x: (6.0 * scale) as f32,
                        half_z: (6.0 * scale) as f32,
                    }),
                    common::translated(at(0.0, 0.0, 0.0)),
                    checker,
                ),
                (
                    TestShape::Analytic(Shape::Plane),
                    common::translated(at(0.0, -0.5, 0.0)),
                    Material::default(),
                ),
            ],
        );
        frames.push((
            format!("generated at scale {scale:e}"),
            common::extract(&mut scene),
            scale,
        ));
    }

    let mut rng = common::Rng::new(0x5eed);
    let (mut checked, mut scenes) = (0usize, Vec::new());
    let (mut back_faces, mut tir, mut behind, mut sent) = (0, 0, 0, 0);
    for (name, rs, scale) in &frames {
        let scale = *scale;
        if !frame_shades_in_lanes(rs) {
            continue;
        }
        let mut scratch = AreaScratch::default();
        // The one-hit shading of a hit of ray (o, d), and its secondary rays.
        let mut one_hit = |o: Vec3A, d: Vec3A, hit: &Hit, spawned: &mut Vec<(Vec3A, Vec3A)>| {
            let s = surface(rs, o, d, hit);
            let mut h = Handed::default();
            let mut queries = Vec::new();
            let mut spawns = Vec::new();
            let local = shade::<true>(
                Baseline,
                rs,
                d,
                &s,
                &mut h.stats,
                &mut scratch,
                |q| queries.push(q),
                |_, k, r| spawns.push((k, r)),
            );
            spawned.extend(spawns.iter().map(|(_, r)| (r.origin, r.dir)));
            h.local = b3(local.to_array());
            h.queries = queries.into_iter().map(query).collect();
            h.spawns = spawns.iter().map(|(k, r)| (*k, secondary(r))).collect();
            h
        };
        // Rays toward every instance that lanes shade, then what they spawn.
        let mut rays = Vec::new();
        for (ii, inst) in rs.instances.iter().enumerate() {
            if lane_material(rs, ii as u32).is_none() {
                continue;
            }
            let size = match inst.shape {
                InstanceShape::Sphere { radius } => radius as f64,
                _ => 2.0 * scale,
            };
            let centre = inst.to_world.affine.translation.as_dvec3();
            for _ in 0..300 {
                let from = centre + rng.unit() * size * rng.range(1.5, 6.0);
                let to = centre + rng.in_ball() * size * 1.2;
                rays.push((common::v(from), common::v((to - from).normalize())));
                // From inside a sphere: back faces at every angle.
                if matches!(inst.shape, InstanceShape::Sphere { .. }) {
                    let from = centre + rng.in_ball() * size * 0.95;
                    rays.push((common::v(from), common::v(rng.unit())));
                }
            }
        }
        // Hits that lanes shade, per instance, with the one-hit answers.
        let mut by_instance: Vec<Vec<(Vec3A, Vec3A, Hit, Handed)>> =
            (0..rs.instances.len()).map(|_| Vec::new()).collect();
        for _depth in 0..8 {
            let mut next = Vec::new();
            for &(o, d) in &rays {
                let hit = intersect(rs, o, d, f32::INFINITY);
                if !hit.is_hit() {
                    continue;
                }
                let handed = one_hit(o, d, &hit, &mut next);
                if lane_material(rs, hit.instance).is_some() {
                    by_instance[hit.instance as usize].push((o, d, hit, handed));
                }
            }
            rays = next;
        }
        let mut lanes = Shaded8::default();
        for (ii, hits) in by_instance.iter().enumerate() {
            let inst = &rs.instances[ii];
            for group in hits.chunks(LANES) {
                let m = lane_material(rs, ii as u32).unwrap();
                let (mut o, mut d) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
                let (mut t, mut shift) = ([0.0; LANES], [0.0; LANES]);
                for (j, (oj, dj, hit, _)) in group.iter().enumerate() {
                    for a in 0..3 {
                        (o[a][j], d[a][j]) = (oj[a], dj[a]);
                    }
                    (t[j], shift[j]) = (hit.t, hit.u);
                }
                shade8(Baseline, rs, inst, m, &o, &d, &t, &shift, &mut lanes);
                for (j, (oj, dj, hit, want)) in group.iter().enumerate() {
                    let mut got = Handed::default();
                    let mut queries = Vec::new();
                    let mut spawns = Vec::new();
                    let local = lanes.hand_on(
                        j,
                        &mut got.stats,
                        |q| queries.push(q),
                        |_, k, r| spawns.push((k, r)),
                    );
                    got.local = b3(local.to_array());
                    got.queries = queries.into_iter().map(query).collect();
                    got.spawns = spawns.iter().map(|(k, r)| (*k, secondary(r))).collect();
                    assert_eq!(got, *want, "{name}: lane {j}, {oj} + t {dj}: {hit:?}");
                    let s = surface(rs, Vec3A::ZERO, *dj, hit);
                    back_faces += (dj.dot(s.ng) > 0.0) as usize;
                    tir += want.stats.total_internal_reflections;
                    behind += want.stats.shadow_skipped_behind;
                    sent += want.queries.len();
                    checked += 1;
                }
            }
        }
        scenes.push(name.clone());
    }
    for name in [
        "whitted.ron",
        "glass_floor.ron",
        "spotlight.ron",
        "generated at scale 1e4",
    ] {
        assert!(scenes.iter().any(|s| s == name), "{name}: {scenes:?}");
    }
    // What the rays reached: enough of every path to mean something.
    // (62,865 lanes, 32,989 back faces, 4,761 under total internal
    // reflection, 20,150 lights behind the surface and 33,333 queries sent,
    // when written; each generated scale gave about 4,500 lanes.)
    assert!(checked > 30_000, "{checked} lanes");
    assert!(
        back_faces > 15_000 && tir > 2_000,
        "{back_faces} back faces, {tir} TIR"
    );
    assert!(
        behind > 10_000 && sent > 15_000,
        "{behind} behind, {sent} sent"
    );
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let render_with = |threads: usize| {
        let mut scene = common::scene("glass_floor.ron");
        scene.settings.width = 160;
        scene.settings.height = 120;
        scene.settings.samples_per_pixel = 4;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| render_scene(&mut scene, &|_| {}))
    };
    let a = render_with(1);
    let b = render_with(2);
    assert_eq!(common::film_bits(&a.film), common::film_bits(&b.film));
    assert_eq!(a.stats, b.stats);
}

const BASE: &str = r#"Scene(
    camera: (position: (0.0, 1.0, -4.0), look_at: (0.0, 0.5, 0.0)),
    render: (width: 48, height: 36),
    materials: { M },
    lights: [ L ],
    objects: [
        (name: "floor", shape: Quad(half_size: (5.0, 5.0)), material: "a"),
        (name: "ball", shape: Sphere(radius: 0.5), material: "a", transform: (translation: (0.0, 0.5, 0.0))),
    ],
)"#;

fn stats_for(materials: &str, lights: &str) -> (wavetrace::RenderStats, FrameSystems) {
    let text = BASE.replace("M", materials).replace("L", lights);
    let mut scene = parse_scene(&text, std::path::Path::new("inline.ron")).unwrap();
    let systems = wavetrace::systems::run_frame_systems(&mut scene);
    let (_, stats) = render_frame(&systems.render, &scene.settings, &|_| {});
    (stats, systems)
}

/// Camera rays of the test scene that hit something.
fn camera_hits(rs: &wavetrace::render::scene::RenderScene) -> u64 {
    use wavetrace::render::{camera, trace};
    let mut hits = 0;
    for y in 0..36 {
        for x in 0..48 {
            let d = camera::direction(
                &rs.camera,
                x as f32 + 0.5,
                y as f32 + 0.5,
                1.0 / 48.0,
                1.0 / 36.0,
            );
            hits += trace::intersect(rs, glam::Vec3A::ZERO, d, f32::INFINITY).is_hit() as u64;
        }
    }
    hits
}

#[test]
fn plan_skips_waves_the_scene_does_not_need() {
    // Pure Lambert, no lights: no shadow, reflection or refraction rays.
    let (s, fs) = stats_for(r#""a": (albedo: (0.5, 0.5, 0.5))"#, "");
    assert!(!fs.plan.shadow_wave && !fs.plan.reflection_wave && !fs.plan.refraction_wave);
    assert!(!fs.render.shadows);
    assert_eq!(s.camera_rays, 48 * 36);
    assert_eq!(s.shadow_rays + s.reflection_rays + s.refraction_rays, 0);

    // A zero-power light is dropped by the plan: still no shadow rays.
    let (s, fs) = stats_for(
        r#""a": (albedo: (0.5, 0.5, 0.5))"#,
        "Point(position: (0.0, 3.0, 0.0), intensity: (0.0, 0.0, 0.0))",
    );
    assert_eq!((fs.render.lights.len(), fs.plan.dark_lights), (0, 1));
    assert_eq!(s.shadow_rays, 0);

    // A light below the floor lights only the ball's underside: every floor
    // hit skips it as "behind", and each ball hit facing it is traced.
    let (s, fs) = stats_for(
        r#""a": (albedo: (0.5, 0.5, 0.5))"#,
        "Directional(direction: (0.0, 1.0, 0.0), irradiance: (1.0, 1.0, 1.0))",
    );
    assert!(s.shadow_rays > 0 && s.shadow_skipped_behind > 10 * s.shadow_rays);
    assert_eq!(
        s.shadow_rays, s.shadow_occluded,
        "the floor blocks all of them"
    );
    assert_eq!(
        s.shadow_rays + s.shadow_skipped_behind,
        camera_hits(&fs.render)
    );

    // A mirror-only scene: reflections but no refraction, no shadow rays.
    let (s, fs) = stats_for(
        r#""a": (diffuse: 0.0, reflect: (0.5, 0.5, 0.5))"#,
        "Point(position: (0.0, 3.0, 0.0), intensity: (1.0, 1.0, 1.0))",
    );
    assert!(fs.plan.reflection_wave && !fs.plan.refraction_wave && !fs.plan.shadow_wave);
    assert!(s.reflection_rays > 0);
    assert_eq!(s.refraction_rays + s.shadow_rays, 0);
}

#[test]
fn weight_culling_is_a_setting_and_is_counted() {
    let text = BASE
        .replace("M", r#""a": (diffuse: 0.0, reflect: (0.3, 0.3, 0.3))"#)
        .replace("L", "");
    let mut scene = parse_scene(&text, std::path::Path::new("inline.ron")).unwrap();
    scene.settings.max_depth = 30;
    scene.settings.min_weight = 0.01; // 0.3^4 = 0.0081 < 0.01: depth 4 is culled
    let rs = common::extract(&mut scene);
    let (_, culled) = render_frame(&rs, &scene.settings, &|_| {});
    assert!(culled.culled_weight > 0);
    assert_eq!(culled.culled_depth, 0);
    scene.settings.min_weight = 0.0;
    let (_, all) = render_frame(&rs, &scene.settings, &|_| {});
    assert_eq!(all.culled_weight, 0);
    assert!(all.reflection_rays > culled.reflection_rays);
}

#[test]
fn background_fills_misses_and_emission_is_added() {
    let text = r#"Scene(
        camera: (position: (0.0, 0.0, -5.0), look_at: (0.0, 0.0, 0.0)),
        render: (width: 9, height: 9),
        background: (0.1, 0.2, 0.3),
        materials: { "glow": (diffuse: 0.0, emission: (2.0, 1.0, 0.5)) },
        objects: [ (shape: Sphere(radius: 1.0), material: "glow") ],
    )"#;
    let mut scene = parse_scene(text, std::path::Path::new("inline.ron")).unwrap();
    let frame = render_scene(&mut scene, &|_| {});
    assert_eq!(frame.film.get(0, 0), Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(frame.film.get(4, 4), Vec3::new(2.0, 1.0, 0.5));
}

#[test]
fn negative_zero_direction_components_still_hit() {
    // obvhs orders slabs by `d < 0` but inverts -0.0 to -inf: a ray straight
    // down with -0.0 x and z once missed a zero-thickness floor's box.
    use wavetrace::render::trace::{intersect, occluded};
    let text = BASE
        .replace("M", r#""a": (albedo: (0.5, 0.5, 0.5))"#)
        .replace("L", "");
    let mut scene = parse_scene(&text, std::path::Path::new("inline.ron")).unwrap();
    let rs = common::extract(&mut scene);
    // 2 units in front of the ball, 1 above the floor, in render space.
    let o = glam::Vec3A::new(2.0, 0.0, 4.0);
    for d in [
        glam::Vec3A::new(-0.0, -1.0, -0.0),
        glam::Vec3A::new(0.0, -1.0, 0.0),
    ] {
        let h = intersect(&rs, o, d, f32::INFINITY);
        assert!(h.is_hit() && (h.t - 1.0).abs() < 1e-6, "{d}: {h:?}");
        assert!(occluded(&rs, o, d, f32::INFINITY), "{d}");
    }
}

#[test]
fn translated_objects_move_rays_without_matrix_products() {
    // The classic scene places its floor and spheres by translations alone:
    // their transforms, both ways, must come out of extraction with an
    // identity linear part bit for bit (no -0.0 from the inversion), or the
    // shortcut of `RayTransform` never runs.
    let mut scene = common::scene("whitted.ron");
    let rs = common::extract(&mut scene);
    assert_eq!(rs.instances.len(), 3);
    for inst in &rs.instances {
        assert!(inst.to_local.is_translation(), "{:?}", inst.to_local);
        assert!(inst.to_world.is_translation(), "{:?}", inst.to_world);
    }
}

#[test]
fn mirrored_meshes_keep_outward_normals() {
    // A unit cube with counter-clockwise outward faces, under a plain and a
    // mirroring (negative determinant) scale: rays from outside always meet
    // the outward side, so glass would refract inward.
    use wavetrace::render::surface::surface;
    use wavetrace::render::trace::intersect;
    let cube = r#"Mesh(
        positions: [(-0.5, -0.5, -0.5), (0.5, -0.5, -0.5), (0.5, 0.5, -0.5), (-0.5, 0.5, -0.5),
                    (-0.5, -0.5, 0.5), (0.5, -0.5, 0.5), (0.5, 0.5, 0.5), (-0.5, 0.5, 0.5)],
        indices: [0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5, 0, 1, 5, 0, 5, 4, 3, 7, 6, 3, 6, 2])"#;
    for scale in [
        "(1.0, 1.0, 1.0)",
        "(-1.0, 1.0, 1.0)",
        "(1.0, -2.0, 1.0)",
        "(-1.0, -1.0, -1.0)",
    ] {
        let text = format!(
            r#"Scene(camera: (position: (0.0, 0.0, -5.0), look_at: (0.0, 0.0, 0.0)),
                objects: [(name: "cube", shape: {cube}, transform: (scale: {scale}, rotation: (10.0, 20.0, 0.0)))])"#
        );
        let mut scene = parse_scene(&text, std::path::Path::new("cube.ron")).unwrap();
        let rs = common::extract(&mut scene);
        let mut hits = 0;
        for (o, d) in [
            (glam::Vec3A::new(0.0, 0.0, 0.0), glam::Vec3A::Z),
            (glam::Vec3A::new(5.0, 0.1, 5.0), -glam::Vec3A::X),
            (glam::Vec3A::new(0.05, 5.0, 5.0), -glam::Vec3A::Y),
        ] {
            let h = intersect(&rs, o, d, f32::INFINITY);
            assert!(h.is_hit(), "scale {scale}");
            let s = surface(&rs, o, d, &h);
            assert!(
                s.ng.dot(d) < 0.0,
                "scale {scale}: inward normal {} for ray {d}",
                s.ng
            );
            hits += 1;
        }
        assert_eq!(hits, 3);
    }
}
