//! The numerical stress suite. Each test's pass criterion is a number, and
//! none is loosened to pass. The normal run uses a fast subset; the full
//! sizes run with `cargo test --release -- --ignored`.

mod common;

use common::{Rng, TestShape, build_scene, camera_at, icosphere, translated, uv_sphere};
use glam::{DQuat, DVec3, Vec3, Vec3A};
use wavetrace::geom::intersect;
use wavetrace::geom::offset::offset_ray_origin;
use wavetrace::geom::optics::{fresnel_dielectric, reflect, refract};
use wavetrace::geom::simd::Level;
use wavetrace::light::Light;
use wavetrace::material::Material;
use wavetrace::render::rays::RayBatch;
use wavetrace::render::render_frame;
use wavetrace::render::scene::RenderScene;
use wavetrace::render::shade::shade;
use wavetrace::render::stats::RenderStats;
use wavetrace::render::surface::surface;
use wavetrace::render::trace::packet::{
    LANES, PacketStacks, intersect_batch_at, occluded_batch_at,
};
use wavetrace::render::trace::{Hit, intersect_at, occluded_at};
use wavetrace::scene::components::{MeshGeometry, Shape, Transform};

const SCALES: [f64; 6] = [1e-4, 1e-2, 1.0, 1e2, 1e4, 1e6];
const FAR: DVec3 = DVec3::new(148376.0, 1234.0, -223423.0);

fn bits(h: &Hit) -> (u32, u32, u32, u32, u32) {
    (
        h.t.to_bits(),
        h.instance,
        h.prim,
        h.u.to_bits(),
        h.v.to_bits(),
    )
}

/// A packet around ray `(o, d)`: the ray itself in lane 0 and seven rays
/// that fan out from it in the same octant (so the batch travels as one
/// packet, with lanes that part ways in the BVH), each with `t_max`.
fn fan(o: Vec3A, d: Vec3A, t_max: f32) -> RayBatch {
    let mut rays = RayBatch::with_capacity(LANES);
    rays.push(o, d, t_max);
    let scale = d.abs().max_element();
    for k in 1..LANES {
        let a = k as f32 * 1e-3;
        // Nudge each component by up to a few tenths of a percent of the
        // largest, keeping its sign.
        let nudge = Vec3A::new(a, -0.7 * a, 0.4 * a) * scale;
        let dk = (d + nudge).copysign(d);
        rays.push(o, dk, t_max);
    }
    rays
}

/// The instruction-set levels this CPU runs, lowest (the baseline) first:
/// every check below runs each level's build of the kernels.
fn levels() -> impl Iterator<Item = Level> {
    Level::ALL.into_iter().filter(|&l| l <= Level::supported())
}

/// The closest hit along `(o, d)` (the build the CPU runs), checked on
/// every ray of the suite against the other levels' builds, and against the
/// packet kernels (every level's build) on a packet of eight rays fanned out
/// from it: the same hit, bit for bit, on every lane as the baseline
/// single-ray kernel's.
fn intersect(rs: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> Hit {
    let h = wavetrace::render::trace::intersect(rs, o, d, t_max);
    let rays = fan(o, d, t_max);
    let mut stacks = PacketStacks::default();
    let mut lanes = Vec::new();
    for level in levels() {
        let s = intersect_at(level, rs, o, d, t_max);
        assert_eq!(
            bits(&h),
            bits(&s),
            "the {level:?} build disagrees with the CPU's on {o} + t {d}"
        );
        let mut out = |first: usize, h: &[Hit]| lanes.push((level, first, h.to_vec()));
        intersect_batch_at(level, rs, &rays, 0..LANES, &mut stacks, &mut out);
    }
    let mut checked = 0;
    for (level, first, hits) in lanes {
        for (i, p) in (first..).zip(hits) {
            let single = intersect_at(
                Level::Baseline,
                rs,
                rays.origin(i),
                rays.direction(i),
                t_max,
            );
            assert_eq!(
                bits(&p),
                bits(&single),
                "{level:?} packet and baseline single-ray kernels disagree on lane {i} around {o} + t {d}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, levels().count() * LANES);
    h
}

/// The packet kernels (every level's build) on ray `(o, d)` in lane 0 of a
/// packet whose other lanes go from `o` into the other seven octants, so
/// that the lanes part ways at once: checked lane by lane against the
/// baseline single-ray kernels, closest and any hit, in `rs` and in
/// `together` (the same scene with `lane_walks_together` set, whose packets
/// of mixed octants hand their lanes' walks over to `walk_lanes`). Those
/// packets run through a kernel of their own, which each batch build calls
/// at its own level, so every level's build of it is checked.
fn scattered(rs: &RenderScene, together: &RenderScene, o: Vec3A, d: Vec3A) {
    let mut rays = RayBatch::with_capacity(LANES);
    for k in 0..LANES {
        let flip = Vec3A::new(
            if k & 1 == 0 { 1.0 } else { -1.0 },
            if k & 2 == 0 { 1.0 } else { -1.0 },
            if k & 4 == 0 { 1.0 } else { -1.0 },
        );
        rays.push(o, d * flip, f32::INFINITY);
    }
    let mut stacks = PacketStacks::default();
    for scene in [rs, together] {
        let mut hits = Vec::new();
        let mut blocked = Vec::new();
        for level in levels() {
            let mut out = |first: usize, h: &[Hit]| hits.extend((first..).zip(h.iter().copied()));
            intersect_batch_at(level, scene, &rays, 0..LANES, &mut stacks, &mut out);
            occluded_batch_at(level, scene, &rays, 0..LANES, &mut stacks, |i, b| {
                blocked.push((i, b))
            });
        }
        let n = levels().count() * LANES;
        assert_eq!((hits.len(), blocked.len()), (n, n));
        for ((i, h), (j, b)) in hits.into_iter().zip(blocked) {
            let (oi, di) = (rays.origin(i), rays.direction(i));
            assert_eq!(
                bits(&h),
                bits(&intersect_at(Level::Baseline, scene, oi, di, f32::INFINITY)),
                "scattered packet: lane {i} of {o} + t {d} (together: {})",
                scene.lane_walks_together
            );
            let (oj, dj) = (rays.origin(j), rays.direction(j));
            assert_eq!(
                b,
                occluded_at(Level::Baseline, scene, oj, dj, f32::INFINITY),
                "scattered packet, any hit: lane {j} of {o} + t {d}"
            );
        }
    }
}

/// Whether anything blocks `(o, d)` before `t_max`, checked like
/// [`intersect`].
fn occluded(rs: &RenderScene, o: Vec3A, d: Vec3A, t_max: f32) -> bool {
    let h = wavetrace::render::trace::occluded(rs, o, d, t_max);
    let rays = fan(o, d, t_max);
    let mut stacks = PacketStacks::default();
    let mut lanes = Vec::new();
    for level in levels() {
        assert_eq!(
            h,
            occluded_at(level, rs, o, d, t_max),
            "the {level:?} build disagrees with the CPU's on {o} + t {d}"
        );
        occluded_batch_at(level, rs, &rays, 0..LANES, &mut stacks, |i, b| {
            lanes.push((level, i, b))
        });
    }
    assert_eq!(lanes.len(), levels().count() * LANES);
    for (level, i, p) in lanes {
        let single = occluded_at(
            Level::Baseline,
            rs,
            rays.origin(i),
            rays.direction(i),
            t_max,
        );
        assert_eq!(
            p, single,
            "{level:?} packet and baseline single-ray kernels disagree on lane {i} around {o} + t {d}"
        );
    }
    h
}

#[test]
fn the_simd_build_runs_where_the_cpu_allows() {
    // On x86-64 the dispatch takes the highest level the CPU has, unless
    // `WAVETRACE_SIMD` caps it (so the comparisons above compare builds,
    // not one with itself).
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
            && std::is_x86_feature_detected!("bmi1")
            && std::is_x86_feature_detected!("bmi2")
            && std::is_x86_feature_detected!("lzcnt")
            && std::is_x86_feature_detected!("popcnt");
        let avx512 = avx2
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512vl")
            && std::is_x86_feature_detected!("avx512bw")
            && std::is_x86_feature_detected!("avx512dq");
        let supported = if avx512 {
            Level::Avx512
        } else if avx2 {
            Level::Avx2
        } else {
            Level::Baseline
        };
        assert_eq!(Level::supported(), supported);
        let cap = std::env::var("WAVETRACE_SIMD")
            .ok()
            .and_then(|v| Level::parse(&v))
            .unwrap_or(Level::Avx512);
        assert_eq!(Level::active(), cap.min(supported));
    }
}

fn f32v(v: DVec3) -> Vec3A {
    Vec3A::new(v.x as f32, v.y as f32, v.z as f32)
}

fn jittered(mut mesh: MeshGeometry, rng: &mut Rng, amount: f64) -> MeshGeometry {
    for p in &mut mesh.positions {
        *p *= (1.0 + amount * rng.range(-1.0, 1.0)) as f32;
    }
    mesh
}

/// Rays from random interior points of a closed mesh aimed exactly at its
/// vertices and edge midpoints: every one must hit the mesh.
fn closed_mesh_misses(
    mesh: &MeshGeometry,
    scale: f64,
    centre: DVec3,
    rays: usize,
    seed: u64,
) -> usize {
    let mut rng = Rng::new(seed);
    let mut scaled = mesh.clone();
    for p in &mut scaled.positions {
        *p *= scale as f32;
    }
    let inner = mesh
        .positions
        .iter()
        .map(|p| p.length())
        .fold(f32::INFINITY, f32::min) as f64;
    let camera = camera_at(centre + DVec3::new(0.0, 0.0, -3.0 * scale), centre);
    let mut scene = build_scene(
        camera,
        Vec3::ZERO,
        &[],
        vec![(
            TestShape::Mesh(scaled.clone()),
            translated(centre),
            Material::default(),
        )],
    );
    let rs = common::extract(&mut scene);
    let mut together = common::extract(&mut scene);
    together.lane_walks_together = true;
    let edges: Vec<(u32, u32)> = scaled
        .indices
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .collect();
    let mut misses = 0;
    for i in 0..rays {
        let interior = centre + rng.in_ball() * (0.5 * inner * scale);
        let target_local = if i % 2 == 0 {
            scaled.positions[rng.below(scaled.positions.len())].as_dvec3()
        } else {
            let (a, b) = edges[rng.below(edges.len())];
            (scaled.positions[a as usize].as_dvec3() + scaled.positions[b as usize].as_dvec3())
                * 0.5
        };
        let o = f32v(interior - rs.origin);
        let target = f32v(centre + target_local - rs.origin);
        let d = (target - o).normalize();
        if !intersect(&rs, o, d, f32::INFINITY).is_hit() {
            misses += 1;
        }
        if i % 4 == 0 {
            scattered(&rs, &together, o, d);
        }
    }
    misses
}

fn closed_mesh_suite(rays: usize) {
    let mut rng = Rng::new(7);
    let meshes = [
        ("icosphere", jittered(icosphere(3), &mut rng, 0.05)),
        ("uv sphere", jittered(uv_sphere(24, 48), &mut rng, 0.05)),
    ];
    let mut total = 0;
    for (name, mesh) in &meshes {
        for (k, &scale) in SCALES.iter().enumerate() {
            for centre in [DVec3::ZERO, FAR] {
                let m = closed_mesh_misses(mesh, scale, centre, rays, 1000 + k as u64);
                assert_eq!(
                    m, 0,
                    "{name} at scale {scale:e}, centre {centre}: {m} of {rays} rays leaked"
                );
                total += rays;
            }
        }
    }
    eprintln!("closed meshes: {total} rays, 0 misses");
}

#[test]
fn closed_meshes_do_not_leak() {
    closed_mesh_suite(4_000);
}

#[test]
#[ignore = "full size: 1M rays per mesh, scale and placement"]
fn closed_meshes_do_not_leak_full() {
    closed_mesh_suite(1_000_000);
}

#[test]
fn integer_grid_mesh_hit_by_axis_aligned_rays() {
    let n = 48u32;
    let mut positions = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            positions.push(Vec3::new(x as f32, y as f32, 0.0));
        }
    }
    let v = |x: u32, y: u32| y * (n + 1) + x;
    let mut indices = Vec::new();
    for y in 0..n {
        for x in 0..n {
            if (x + y) % 2 == 0 {
                indices.push([v(x, y), v(x + 1, y), v(x + 1, y + 1)]);
                indices.push([v(x, y), v(x + 1, y + 1), v(x, y + 1)]);
            } else {
                indices.push([v(x, y), v(x + 1, y), v(x, y + 1)]);
                indices.push([v(x + 1, y), v(x + 1, y + 1), v(x, y + 1)]);
            }
        }
    }
    let mesh = MeshGeometry {
        positions,
        normals: None,
        indices,
        ..Default::default()
    };
    let mut scene = build_scene(
        camera_at(DVec3::new(0.0, 0.0, 10.0), DVec3::new(0.0, 0.0, 0.0)),
        Vec3::ZERO,
        &[],
        vec![(
            TestShape::Mesh(mesh),
            Transform::default(),
            Material::default(),
        )],
    );
    let rs = common::extract(&mut scene);
    let mut misses = 0;
    let mut rays = 0;
    // Quarter-integer lattice: vertices, edges, diagonals and cell centres.
    for j in 0..=4 * n {
        for i in 0..=4 * n {
            let (x, y) = (i as f32 / 4.0, j as f32 / 4.0);
            for (o, d) in [
                (Vec3A::new(x, y, 10.0), Vec3A::new(0.0, 0.0, -1.0)),
                (Vec3A::new(x, y, -10.0), Vec3A::new(0.0, 0.0, 1.0)),
                (Vec3A::new(x, y, 10.0), Vec3A::new(-0.0, -0.0, -1.0)),
            ] {
                let o = o - Vec3A::new(0.0, 0.0, 10.0); // render space: camera at z = 10
                rays += 1;
                let h = intersect(&rs, o, d, f32::INFINITY);
                // The grid is the render-space plane z = -10, 10 away.
                if !h.is_hit() || (h.t - 10.0).abs() > 1e-5 {
                    misses += 1;
                }
            }
        }
    }
    assert_eq!(
        misses, 0,
        "{misses} of {rays} axis-aligned rays missed the grid"
    );
}

/// Random transformed spheres and random triangles spanning 1e-4..1e6: rays
/// spawned from their hits (reflected, refracted, towards a light) never hit
/// the surface they leave.
#[test]
fn spawned_rays_never_re_hit_their_surface() {
    let mut rng = Rng::new(99);
    let mut checked = 0;
    let mut false_hits = 0;
    for case in 0..400 {
        let scale = 10f64.powf(rng.range(-4.0, 6.0));
        let centre = DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ) * scale
            * 3.0;
        let sphere = case % 2 == 0;
        let (shape, transform) = if sphere {
            let t = Transform {
                translation: centre,
                rotation: DQuat::from_euler(
                    glam::EulerRot::XYZ,
                    rng.range(0.0, 6.0),
                    rng.range(0.0, 6.0),
                    rng.range(0.0, 6.0),
                ),
                scale: DVec3::new(
                    rng.range(0.3, 3.0),
                    rng.range(0.3, 3.0),
                    rng.range(0.3, 3.0),
                ),
            };
            (
                TestShape::Analytic(Shape::Sphere {
                    radius: scale as f32,
                }),
                t,
            )
        } else {
            let p = |rng: &mut Rng| (rng.unit() * scale).as_vec3();
            let tri = MeshGeometry {
                positions: vec![p(&mut rng), p(&mut rng), p(&mut rng)],
                normals: None,
                indices: vec![[0, 1, 2]],
                ..Default::default()
            };
            (TestShape::Mesh(tri), translated(centre))
        };
        // The camera stands off at a random direction, 10 units of scale away.
        let eye = centre + rng.unit() * scale * 10.0;
        let mut scene = build_scene(
            camera_at(eye, centre),
            Vec3::ZERO,
            &[],
            vec![(shape, transform, Material::default())],
        );
        let rs = common::extract(&mut scene);
        for _ in 0..50 {
            let target = f32v(centre + rng.in_ball() * scale * 0.9 - rs.origin);
            let d = target.normalize();
            let h = intersect(&rs, Vec3A::ZERO, d, f32::INFINITY);
            if !h.is_hit() {
                continue;
            }
            let s = surface(&rs, Vec3A::ZERO, d, &h);
            let n = if d.dot(s.ng) < 0.0 { s.ng } else { -s.ng };
            let out_dir = (Vec3A::from(rng.unit().as_vec3()) + n * 1.01).normalize(); // towards a light
            let mut dirs = vec![reflect(d, n), out_dir];
            if let Some(t) = refract(d, n, 1.0 / 1.5) {
                dirs.push(t);
            }
            for w in dirs {
                let o = offset_ray_origin(s.p, s.p_err, s.ng, w);
                let h2 = intersect(&rs, o, w, f32::INFINITY);
                checked += 1;
                // Leaving a convex surface outward, or a plane either way, any
                // hit is false. Going into a sphere, a true hit is at the far
                // side: false only if it is next to the origin.
                let inward = w.dot(n) < 0.0;
                let bad = if sphere && inward {
                    h2.is_hit() && (h2.t as f64) < 1e-3 * scale * 0.3
                } else {
                    h2.is_hit()
                };
                if bad {
                    false_hits += 1;
                }
                if !inward && occluded(&rs, o, w, f32::INFINITY) {
                    false_hits += 1;
                }
            }
        }
    }
    assert!(checked > 20_000, "{checked}");
    assert_eq!(
        false_hits, 0,
        "{false_hits} false self-hits in {checked} spawned rays"
    );
}

/// Sphere on a plane under a point light, at every scale: no pixel where the
/// light is analytically visible (n.l > 0.01) is shadowed.
#[test]
fn no_shadow_acne_at_any_scale() {
    for &s in &SCALES {
        for base in [DVec3::ZERO, FAR] {
            let centre = base + DVec3::new(0.0, s, 0.0);
            let light_pos = base + DVec3::new(3.0 * s, 5.0 * s, -2.0 * s);
            let matte = Material::default();
            let mut scene = build_scene(
                camera_at(
                    base + DVec3::new(0.5 * s, 2.5 * s, -6.0 * s),
                    base + DVec3::new(0.0, 0.5 * s, 0.0),
                ),
                Vec3::ZERO,
                &[Light::Point {
                    position: light_pos,
                    intensity: Vec3::splat((s * s) as f32),
                }],
                vec![
                    (
                        TestShape::Analytic(Shape::Plane),
                        translated(base),
                        matte.clone(),
                    ),
                    (
                        TestShape::Analytic(Shape::Sphere { radius: s as f32 }),
                        translated(centre),
                        matte,
                    ),
                ],
            );
            scene.settings.width = 96;
            scene.settings.height = 72;
            let rs = common::extract(&mut scene);
            let (w, h) = (96, 72);
            let mut wrong = 0;
            let mut lit = 0;
            let mut stats = RenderStats::default();
            for y in 0..h {
                for x in 0..w {
                    let d = wavetrace::render::camera::direction(
                        &rs.camera,
                        x as f32 + 0.5,
                        y as f32 + 0.5,
                        1.0 / w as f32,
                        1.0 / h as f32,
                    );
                    let hit = intersect(&rs, Vec3A::ZERO, d, f32::INFINITY);
                    if !hit.is_hit() {
                        continue;
                    }
                    let surf = surface(&rs, Vec3A::ZERO, d, &hit);
                    // Analytic answer in f64 from the hit point.
                    let p = rs.origin + Vec3::from(surf.p).as_dvec3();
                    let on_sphere = hit.instance == sphere_instance(&rs);
                    let n = if on_sphere {
                        (p - centre).normalize()
                    } else {
                        DVec3::Y
                    };
                    let to_light = light_pos - p;
                    let l = to_light.normalize();
                    if n.dot(l) <= 0.01 {
                        continue;
                    }
                    // Segment p -> light against the sphere, with a margin
                    // for rays that graze its silhouette.
                    let oc = p - centre;
                    let b = oc.dot(l);
                    let c = oc.length_squared() - s * s;
                    let disc = b * b - c;
                    let blocked = disc > 0.0 && {
                        let t = -b - disc.sqrt();
                        t > 1e-6 * s && t < to_light.length()
                    };
                    let grazing = (disc.abs()).sqrt() < 1e-3 * s;
                    if blocked || grazing {
                        continue;
                    }
                    lit += 1;
                    let mut shadowed = true;
                    let mut area = Default::default();
                    shade::<false>(
                        wavetrace::geom::simd::Baseline,
                        &rs,
                        d,
                        &surf,
                        &mut stats,
                        &mut area,
                        |q| shadowed = occluded(&rs, q.origin, q.dir, q.t_max),
                        |_, _, _| {},
                    );
                    if shadowed {
                        wrong += 1;
                    }
                }
            }
            assert!(lit > 2000, "scale {s:e}: only {lit} lit pixels");
            assert_eq!(
                wrong, 0,
                "scale {s:e} at {base}: {wrong} of {lit} lit pixels shadowed"
            );
        }
    }
}

fn sphere_instance(rs: &RenderScene) -> u32 {
    rs.instances
        .iter()
        .position(|i| {
            matches!(
                i.shape,
                wavetrace::render::scene::InstanceShape::Sphere { .. }
            )
        })
        .unwrap() as u32
}

#[test]
fn dielectric_sweep_through_the_critical_angle() {
    let critical = (1.0f64 / 1.5).asin();
    for i in 0..=2000 {
        // 30..60 degrees from inside the glass, through 41.81.
        let theta = (30.0 + 30.0 * i as f64 / 2000.0).to_radians();
        let d = Vec3A::new(theta.sin() as f32, -theta.cos() as f32, 0.0);
        let t = refract(d, Vec3A::Y, 1.5);
        let f = fresnel_dielectric(theta.cos() as f32, 1.5) as f64;
        if theta > critical + 1e-6 {
            assert!(t.is_none(), "transmitted under TIR at {theta}");
            assert_eq!(f, 1.0);
        } else if theta < critical - 1e-6 {
            assert!(t.is_some());
            // T from the transmission amplitudes (not 1 - R): R + T = 1.
            let (n1, n2) = (1.5f64, 1.0f64);
            let ci = theta.cos() as f32 as f64; // the cosine the renderer is given
            let st = n1 / n2 * (1.0 - ci * ci).sqrt();
            let ct = (1.0 - st * st).sqrt();
            let ts = 2.0 * n1 * ci / (n1 * ci + n2 * ct);
            let tp = 2.0 * n1 * ci / (n2 * ci + n1 * ct);
            let factor = (n2 * ct) / (n1 * ci);
            let trans = 0.5 * factor * (ts * ts + tp * tp);
            assert!(
                (f + trans - 1.0).abs() < 1e-6,
                "R + T = {} at {theta}",
                f + trans
            );
            // Out through the surface and back in restores the direction.
            let out = t.unwrap();
            let back = refract(-out, -Vec3A::Y, 1.0 / 1.5).unwrap();
            assert!(
                (back + d).length() < 1e-5 || (back - -d).length() < 1e-5,
                "{back} vs {d}"
            );
        }
    }
}

#[test]
fn glass_sphere_in_uniform_light_stays_uniform() {
    let glass = Material {
        diffuse: 0.0,
        ambient: 0.0,
        reflect: Vec3::ONE,
        transmit: Vec3::ONE,
        fresnel: true,
        ..Material::default()
    };
    let mut scene = build_scene(
        camera_at(DVec3::new(0.0, 0.0, -3.0), DVec3::ZERO),
        Vec3::ONE,
        &[],
        vec![(
            TestShape::Analytic(Shape::Sphere { radius: 1.0 }),
            Transform::default(),
            glass,
        )],
    );
    scene.settings.width = 64;
    scene.settings.height = 64;
    scene.settings.max_depth = 16;
    let frame = wavetrace::render_scene(&mut scene, &|_| {});
    let mean =
        frame.film.pixels.iter().map(|p| p.x as f64).sum::<f64>() / frame.film.pixels.len() as f64;
    eprintln!("glass sphere in uniform light: mean {mean:.5}");
    assert!((mean - 1.0).abs() < 0.025, "mean {mean}");
    assert_eq!(frame.stats.non_finite_pixels, 0);
    assert!(frame.film.pixels.iter().all(|p| p.is_finite()));
}

#[test]
fn bad_rays_and_degenerate_triangles_report_nothing() {
    let mesh = MeshGeometry {
        positions: vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(2.0, 0.0, 0.0), // collinear
            Vec3::Y,
            Vec3::Y,
            Vec3::Y, // a point
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.5, 1e-7, 1.0), // needle
        ],
        normals: Some(vec![Vec3::ZERO; 9]),
        indices: vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]],
        ..Default::default()
    };
    let mut scene = build_scene(
        camera_at(DVec3::new(0.5, 0.0, -3.0), DVec3::new(0.5, 0.0, 0.0)),
        Vec3::ZERO,
        &[],
        vec![
            (
                TestShape::Mesh(mesh),
                Transform::default(),
                Material::default(),
            ),
            (
                TestShape::Analytic(Shape::Sphere { radius: 0.2 }),
                translated(DVec3::new(3.0, 0.0, 0.0)),
                Material::default(),
            ),
        ],
    );
    let rs = common::extract(&mut scene);
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    for (o, d) in [
        (Vec3A::new(nan, 0.0, 0.0), Vec3A::Z),
        (Vec3A::new(0.5, inf, 0.0), Vec3A::Z),
        (Vec3A::ZERO, Vec3A::new(nan, 0.0, 1.0)),
        (Vec3A::ZERO, Vec3A::new(0.0, -inf, 1.0)),
        (Vec3A::ZERO, Vec3A::ZERO),
    ] {
        assert!(!intersect(&rs, o, d, f32::INFINITY).is_hit(), "{o} {d}");
        assert!(!intersect(&rs, o, d, nan).is_hit(), "{o} {d}");
    }
    // Sweep rays over the degenerate triangles: none is ever hit, and hits
    // on the needle have sane barycentrics.
    let mut rng = Rng::new(5);
    for _ in 0..20_000 {
        let target = Vec3A::new(
            rng.range(-0.5, 2.5) as f32,
            rng.range(-0.5, 1.5) as f32,
            rng.range(-0.1, 1.1) as f32,
        );
        let o = Vec3A::new(0.0, 0.0, -3.0) - Vec3A::new(0.5, 0.0, -3.0);
        let d = (target - Vec3A::new(0.5, 0.0, -3.0)).normalize();
        let h = intersect(&rs, o, d, f32::INFINITY);
        if h.is_hit() && h.instance != sphere_instance(&rs) {
            let blas = &rs.meshes[0];
            let [a, b, _] = blas.triangles[h.prim as usize];
            assert!((a - b).length() > 0.5, "a degenerate triangle was hit");
            assert!(h.u >= 0.0 && h.v >= 0.0 && h.u + h.v <= 1.0 + 1e-6 && h.t.is_finite());
            let s = surface(&rs, o, d, &h);
            assert!(
                s.ns.is_finite() && (s.ns.length() - 1.0).abs() < 1e-5,
                "zero normals fall back"
            );
        }
    }
}

/// The classic scene moved 0, 1e3, 1e5 and 1e6 from the origin.
#[test]
fn far_from_the_origin_renders_like_at_the_origin() {
    use wavetrace::scene::components::Camera;
    let render_at = |offset: f64| {
        let mut scene = common::scene("whitted.ron");
        scene.settings.width = 160;
        scene.settings.height = 120;
        // Even offsets in x and -z keep the checker's parity.
        let shift = DVec3::new(offset, offset, -offset);
        for c in scene.world.query_mut::<&mut Camera>() {
            c.position += shift;
            c.look_at += shift;
        }
        for l in scene.world.query_mut::<&mut Light>() {
            if let Light::Point { position, .. } | Light::Spot { position, .. } = l {
                *position += shift;
            }
        }
        for t in scene.world.query_mut::<&mut Transform>() {
            t.translation += shift;
        }
        wavetrace::render_scene(&mut scene, &|_| {}).film
    };
    let base = render_at(0.0);
    for offset in [1e3, 1e5, 1e6] {
        let moved = render_at(offset);
        let close = base
            .pixels
            .iter()
            .zip(&moved.pixels)
            .filter(|(a, b)| (**a - **b).abs().max_element() <= 1.0 / 255.0)
            .count();
        let share = close as f64 / base.pixels.len() as f64;
        eprintln!(
            "offset {offset:e}: {:.3}% of pixels within 1/255",
            share * 100.0
        );
        assert!(
            share >= 0.999,
            "offset {offset:e}: only {:.4}% within 1/255",
            share * 100.0
        );
    }
}

#[test]
fn grazing_rays_over_a_huge_floor_agree_with_f64() {
    let half = 5e5;
    let mut scene = build_scene(
        camera_at(DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 1.0)),
        Vec3::ZERO,
        &[],
        vec![(
            TestShape::Analytic(Shape::Quad {
                half_x: half as f32,
                half_z: half as f32,
            }),
            Transform::default(),
            Material::default(),
        )],
    );
    let rs = common::extract(&mut scene);
    let mut checked = 0;
    for i in 0..=500 {
        let theta = 10f64.powf(-7.0 + 5.0 * i as f64 / 500.0); // 1e-7 .. 1e-2 rad below horizontal
        for k in 0..16 {
            let phi = k as f64 * 0.39 + 0.05;
            let d = DVec3::new(
                theta.cos() * phi.cos(),
                -theta.sin(),
                theta.cos() * phi.sin(),
            );
            // f64 brute force: the landing point of a ray from height 1.
            let t = 1.0 / theta.sin();
            let land = DVec3::ZERO + d * t;
            let inside = land.x.abs() <= half && land.z.abs() <= half;
            let margin = (land.x.abs() - half).abs().min((land.z.abs() - half).abs()) / half;
            if margin < 1e-5 {
                continue; // within rounding of the edge: either answer is right
            }
            let hit = intersect(&rs, Vec3A::ZERO, f32v(d), f32::INFINITY).is_hit();
            assert_eq!(hit, inside, "theta {theta:e}, phi {phi}");
            checked += 1;
        }
    }
    assert!(checked > 7000);
}

/// f64 Moller-Trumbore, for the brute-force reference.
fn tri_f64(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64)> {
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    let t = e2.dot(q) * inv;
    let margin = u.min(v).min(1.0 - u - v);
    (margin >= 0.0 && t > 0.0).then_some((t, margin))
}

#[test]
fn bvh_traversal_matches_f64_brute_force() {
    let mut rng = Rng::new(2024);
    let mut compared = 0;
    for scene_no in 0..6 {
        let scale = 10f64.powi(scene_no - 2);
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for i in 0..1500u32 {
            let c = rng.in_ball() * scale;
            for _ in 0..3 {
                positions.push((c + rng.in_ball() * scale * 0.08).as_vec3());
            }
            indices.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let mesh = MeshGeometry {
            positions: positions.clone(),
            normals: None,
            indices: indices.clone(),
            ..Default::default()
        };
        let eye = DVec3::new(0.0, 0.0, -3.0 * scale);
        let mut scene = build_scene(
            camera_at(eye, DVec3::ZERO),
            Vec3::ZERO,
            &[],
            vec![(
                TestShape::Mesh(mesh),
                Transform::default(),
                Material::default(),
            )],
        );
        let rs = common::extract(&mut scene);
        let blas = &rs.meshes[0];
        for _ in 0..3000 {
            let o_world = rng.in_ball() * scale * 1.5 + DVec3::new(0.0, 0.0, -0.5 * scale);
            let d = rng.unit();
            let o = f32v(o_world - eye);
            let d32 = f32v(d);
            // Brute force in f64 on the same f32 inputs.
            let (od, dd) = (Vec3::from(o).as_dvec3(), Vec3::from(d32).as_dvec3());
            let mut best: Option<(f64, f64, usize)> = None;
            for (k, t) in indices.iter().enumerate() {
                let v = |i: u32| positions[i as usize].as_dvec3() - eye;
                if let Some((t, m)) = tri_f64(od, dd, v(t[0]), v(t[1]), v(t[2]))
                    && best.is_none_or(|b| t < b.0)
                {
                    best = Some((t, m, k));
                }
            }
            let h = intersect(&rs, o, d32, f32::INFINITY);
            match best {
                Some((t, margin, k)) if margin > 1e-6 => {
                    // f32 inputs carry ~6e-8 relative error of the largest
                    // coordinate, and a plane hit amplifies a position error
                    // by 1/cos of the incidence: t is compared to 16 times
                    // that bound.
                    let v = |i: u32| positions[i as usize].as_dvec3();
                    let [a, b, c] = indices[k].map(v);
                    let cos = (b - a).cross(c - a).normalize().dot(dd).abs().max(1e-3);
                    let tol = 1e-6 * (od.length() + 2.0 * scale) / cos + 1e-6 * t;
                    assert!(h.is_hit(), "scene {scene_no}: missed triangle {k} at t {t}");
                    let tri = blas.triangles[h.prim as usize];
                    let same = indices[k]
                        .iter()
                        .zip(&tri)
                        .all(|(&i, p)| Vec3A::from(positions[i as usize]) == *p);
                    // Either the same triangle, or another one crossing it
                    // at the same distance.
                    assert!(
                        ((h.t as f64) - t).abs() <= tol,
                        "scene {scene_no}: t {} vs {t} (same triangle: {same})",
                        h.t
                    );
                    compared += 1;
                }
                None => {
                    assert!(
                        !h.is_hit(),
                        "scene {scene_no}: hit at {} where f64 sees nothing",
                        h.t
                    );
                    compared += 1;
                }
                _ => {}
            }
        }
    }
    assert!(compared > 15_000, "{compared}");
}

#[test]
fn ray_leaving_from_inside_a_sphere_hits_its_far_side() {
    let r = intersect::sphere(Vec3A::new(0.1, 0.2, 0.0), Vec3A::X, 1.0, f32::INFINITY).unwrap();
    let expected = (1.0f64 - 0.04).sqrt() - 0.1;
    assert!((r as f64 - expected).abs() < 1e-6);
}

#[test]
fn rendering_never_makes_non_finite_pixels() {
    for file in common::scenes_dir_files() {
        let mut scene = wavetrace::load_scene(&file).unwrap();
        scene.settings.width = 80;
        scene.settings.height = 60;
        let rs = common::extract(&mut scene);
        let (film, stats) = render_frame(&rs, &scene.settings, &|_| {});
        assert_eq!(stats.non_finite_pixels, 0, "{}", file.display());
        assert!(film.pixels.iter().all(|p| p.is_finite()));
    }
}
