//! Whitted shading of eight hits at once, in structure-of-arrays lanes: the
//! hit reconstruction of [`surface`](super::surface::surface) and the local
//! terms, shadow queries and secondary rays of
//! [`shade`](super::shade::shade), for eight hits on one analytic instance
//! (a sphere, quad or plane placed by a translation) with an untextured
//! material, in a plain frame ([`RenderScene::plain_shading`]).
//!
//! Each line of the one-hit arithmetic is a loop over the eight lanes, in
//! the same order and with the same operations (none fused; glam's
//! three-component dot products summed `(x + y) + z`, its normalisation a
//! division by the length, its reciprocal length `1 / sqrt`), so each
//! lane's answer is the one-hit code's, bit for bit, and the loops run as
//! eight-wide vector code under the AVX2 dispatch. Branches on the lane
//! become selects: both sides are computed and one is kept. What depends on
//! the instance and the material alone (the shape, the lights, the
//! material's weights) is decided once for the eight.
//!
//! The lanes' results are handed back whole ([`Shaded8`]); the wave loop
//! then adds them to the pixels and the next waves lane by lane, in the
//! order the one-hit code would, so the waves and the sums are the same.
//! (`tests/pipeline.rs` holds every lane to `surface` and `shade` on the
//! shipped scenes' hits, and the frames to the full build's.)

use std::f32::consts::FRAC_1_PI;

use glam::{Vec3, Vec3A};

use super::scene::{Instance, InstanceShape, RenderScene};
use super::shade::{SHADOW_END, Secondary, ShadowQuery, Spawned};
use super::stats::RenderStats;
use crate::geom::float::{finite_by_difference, gamma};
use crate::geom::offset::round_away_lane;
use crate::geom::simd::Simd;
use crate::light::Light;
use crate::material::{Albedo, Material};

/// Hits shaded at once.
pub const LANES: usize = 8;

/// The most lights a frame may have for its hits to be shaded in lanes
/// (each light's lanes are held until the eight are handed on).
pub const MAX_LIGHTS: usize = 4;

/// One value per lane.
pub type F8 = [f32; LANES];
/// Three-component vectors in lanes: `v[axis][lane]`.
pub type V8 = [F8; 3];

/// One light's shadow queries for the eight lanes.
#[derive(Clone, Copy, Debug, Default)]
pub struct LightLanes {
    /// The lanes that ask a shadow query of this light.
    pub send: u8,
    /// The lanes skipped because the light is behind the surface.
    pub behind: u8,
    /// The lanes skipped because the light brings nothing.
    pub dark: u8,
    /// Each query's origin, direction and (the light's) far bound.
    pub origin: V8,
    pub dir: V8,
    pub t_max: f32,
    /// What the light adds to each lane's hit if nothing is in the way.
    pub contribution: V8,
}

/// The reflected or refracted rays of the eight lanes.
#[derive(Clone, Copy, Debug, Default)]
pub struct SpawnLanes {
    /// The lanes with such a ray, of nonzero weight.
    pub mask: u8,
    pub origin: V8,
    pub dir: V8,
    pub weight: V8,
}

/// What shading found in each lane, for the wave loop to hand on.
#[derive(Clone, Copy, Debug, Default)]
pub struct Shaded8 {
    /// Emission and ambient terms.
    pub local: V8,
    /// How many lights were asked: the frame's lights where the material
    /// is lit and the frame has shadow rays, else none. `lights[j]` holds
    /// light `j`'s queries.
    pub asked: usize,
    pub lights: [LightLanes; MAX_LIGHTS],
    /// The lanes under total internal reflection.
    pub tir: u8,
    pub reflected: SpawnLanes,
    pub refracted: SpawnLanes,
}

impl Shaded8 {
    /// Hands on lane `j` as [`shade`](super::shade::shade) hands on a hit:
    /// calls `shadow` with each of its shadow queries in light order
    /// (counting the lights it skips in `stats`), then `spawn` with its
    /// reflected and then its refracted ray; returns its emission and
    /// ambient terms.
    #[inline(always)]
    pub fn hand_on(
        &self,
        j: usize,
        stats: &mut RenderStats,
        mut shadow: impl FnMut(ShadowQuery),
        mut spawn: impl FnMut(&mut RenderStats, Spawned, Secondary),
    ) -> Vec3 {
        let at = |v: &V8| Vec3A::new(v[0][j], v[1][j], v[2][j]);
        let bit = 1u8 << j;
        for l in &self.lights[..self.asked] {
            if l.send & bit != 0 {
                shadow(ShadowQuery {
                    origin: at(&l.origin),
                    dir: at(&l.dir),
                    t_max: l.t_max,
                    contribution: at(&l.contribution).into(),
                    area: false,
                });
            } else if l.behind & bit != 0 {
                stats.shadow_skipped_behind += 1;
            } else {
                stats.shadow_skipped_dark += 1;
            }
        }
        if self.tir & bit != 0 {
            stats.total_internal_reflections += 1;
        }
        for (rays, spawned) in [
            (&self.reflected, Spawned::Reflected),
            (&self.refracted, Spawned::Refracted),
        ] {
            if rays.mask & bit != 0 {
                let ray = Secondary {
                    origin: at(&rays.origin),
                    dir: at(&rays.dir),
                    weight: at(&rays.weight).into(),
                };
                spawn(stats, spawned, ray);
            }
        }
        at(&self.local).into()
    }
}

/// Whether lanes of eight can shade the frame's hits: a plain frame
/// ([`shade`](super::shade::shade)'s `PLAIN` build) of at most
/// [`MAX_LIGHTS`] lights.
#[inline]
pub fn frame_shades_in_lanes(scene: &RenderScene) -> bool {
    scene.plain_shading && scene.lights.len() <= MAX_LIGHTS
}

/// The material of instance `ii`'s hits if lanes can shade them: a sphere,
/// quad or plane placed by a translation (its surface point is moved by
/// additions, its normal not at all), with an untextured material.
///
/// Checked for each group of eight hits (a few loads and comparisons): a
/// flag decided at extraction instead, in the render data or on the
/// instance, took more instructions (the classic scene 534.6 M and 536.3 M
/// against 532.8 M, callgrind, 320x180, 9 spp), where the larger code kept
/// fewer values in registers.
#[inline]
pub fn lane_material(scene: &RenderScene, ii: u32) -> Option<&Material> {
    let inst = &scene.instances[ii as usize];
    if matches!(inst.shape, InstanceShape::Mesh(_))
        || !inst.to_local.is_translation()
        || !inst.to_world.is_translation()
        || !inst.normal_to_world.is_identity()
    {
        return None;
    }
    // An analytic instance's hits are all in its first slot.
    let m = &scene.materials[scene.material_slots[inst.materials as usize] as usize];
    m.albedo_texture.is_none().then_some(m)
}

/// Lane masks: all ones where a condition holds, zero where not (the form
/// vector comparisons give, and selects take).
type M8 = [u32; LANES];

/// The eight lanes of `f(i)`. A loop of eight independent lanes, which the
/// optimiser turns into vector instructions.
#[inline(always)]
fn f8(f: impl Fn(usize) -> f32) -> F8 {
    let mut out = [0.0; LANES];
    for (i, x) in out.iter_mut().enumerate() {
        *x = f(i);
    }
    out
}

/// The three axes of `f(a)`, as [`f8`] makes lanes (a loop, not
/// `std::array::from_fn`, whose closures the optimiser left out of line).
#[inline(always)]
fn v8(f: impl Fn(usize) -> F8) -> V8 {
    let mut out = [[0.0; LANES]; 3];
    for (a, x) in out.iter_mut().enumerate() {
        *x = f(a);
    }
    out
}

/// The mask of lanes where `f(i)` holds.
#[inline(always)]
fn m8(f: impl Fn(usize) -> bool) -> M8 {
    let mut out = [0; LANES];
    for (i, x) in out.iter_mut().enumerate() {
        *x = (f(i) as u32).wrapping_neg();
    }
    out
}

/// `if m { a } else { b }`, lane by lane, on the floats' bits.
#[inline(always)]
fn sel(m: u32, a: f32, b: f32) -> f32 {
    f32::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// The lanes of mask `m` as bits, lane `i` bit `i`.
#[inline(always)]
fn bits(isa: impl Simd, m: &M8) -> u8 {
    let mut v = [0i32; LANES];
    for (v, m) in v.iter_mut().zip(m) {
        *v = *m as i32;
    }
    isa.sign_mask(&v)
}

/// `v` for every lane.
#[inline(always)]
fn splat3(v: [f32; 3]) -> V8 {
    [[v[0]; LANES], [v[1]; LANES], [v[2]; LANES]]
}

/// `(a . b)` in each lane, summed as glam's `Vec3A::dot`.
#[inline(always)]
fn dot(a: &V8, b: &V8) -> F8 {
    f8(|i| a[0][i] * b[0][i] + a[1][i] * b[1][i] + a[2][i] * b[2][i])
}

/// `identity_times` (`geom::offset`) in each lane: `v` where all three
/// components have their sign bit set, else `v + 0.0`.
#[inline(always)]
fn identity_times(v: &V8) -> V8 {
    let neg = m8(|i| (v[0][i].to_bits() & v[1][i].to_bits() & v[2][i].to_bits()) >> 31 != 0);
    v8(|a| f8(|i| sel(neg[i], v[a][i], v[a][i] + 0.0)))
}

/// `RayOrigins::toward` (`geom::offset`) in each lane: the origin for the
/// ray leaving `p` in direction `w`, with the offset `offset` along the
/// geometric normal `n`.
#[inline(always)]
fn toward(p: &V8, n: &V8, offset: &V8, w: &V8) -> V8 {
    let side = dot(w, n);
    let back = m8(|i| side[i] < 0.0);
    let mut out = [[0.0; LANES]; 3];
    for a in 0..3 {
        for i in 0..LANES {
            let o = sel(back[i], -offset[a][i], offset[a][i]);
            out[a][i] = round_away_lane(p[a][i] + o, o);
        }
    }
    out
}

/// `Vec3::max_element`: `max(max(x, y), z)` with `a > b ? a : b`.
#[inline(always)]
fn max_element(x: f32, y: f32, z: f32) -> f32 {
    let max = |a, b| if a > b { a } else { b };
    max(max(x, y), z)
}

/// `fresnel_dielectric` (`geom::optics`), its early return a select.
#[inline(always)]
fn fresnel(cos_i: f32, eta: f32) -> f32 {
    let cos_i = (cos_i as f64).clamp(0.0, 1.0);
    let eta = eta as f64;
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    let cos_t = (1.0 - sin2_t).sqrt();
    let r_s = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_p = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let f = (0.5 * (r_s * r_s + r_p * r_p)) as f32;
    if sin2_t >= 1.0 { 1.0 } else { f }
}

/// Shades lanes of hits on instance `inst`, whose material is `m`
/// ([`lane_material`]), in a frame that [`frame_shades_in_lanes`]: lane
/// `i`'s hit is at render-space parameter `t[i]` of the unit-direction ray
/// `o + t d` (lane `i` of `o` and `d`), and `shift[i]` is the parameter
/// shift the hit kept ([`Hit::u`](super::trace::Hit::u)). Every lane is
/// computed; those that hold no such hit are the caller's to ignore.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn shade8(
    isa: impl Simd,
    scene: &RenderScene,
    inst: &Instance,
    m: &Material,
    o: &V8,
    d: &V8,
    t: &F8,
    shift: &F8,
    out: &mut Shaded8,
) {
    debug_assert!(frame_shades_in_lanes(scene));

    // `RayTransform::ray_shifted`: the hit's local ray, by a translation.
    let to_local = inst.to_local.affine.translation.to_array();
    let (o2, dl) = (identity_times(o), identity_times(d));
    let len2 = dot(&dl, &dl);
    let moves = m8(|i| len2[i] > 0.0);
    let ol: V8 = v8(|a| {
        f8(|i| {
            let moved = o2[a][i] + to_local[a];
            sel(moves[i], moved + dl[a][i] * shift[i], moved)
        })
    });
    let tl = f8(|i| t[i] - shift[i]);

    // The local point, its error and the local normal.
    let (pl, err, ngl): (V8, V8, V8) = match inst.shape {
        InstanceShape::Sphere { radius } => {
            let q: V8 = v8(|a| f8(|i| ol[a][i] + tl[i] * dl[a][i]));
            let len2 = dot(&q, &q);
            // Re-projected onto the sphere.
            let s = f8(|i| radius / len2[i].sqrt());
            let pl: V8 = v8(|a| f8(|i| q[a][i] * s[i]));
            let err = v8(|a| f8(|i| gamma(5) * pl[a][i].abs()));
            (pl, err, pl)
        }
        InstanceShape::Quad { .. } | InstanceShape::Plane => {
            let step: V8 = v8(|a| f8(|i| tl[i] * dl[a][i]));
            let mut pl: V8 = v8(|a| f8(|i| ol[a][i] + step[a][i]));
            let mut err: V8 = v8(|a| f8(|i| gamma(5) * (ol[a][i].abs() + step[a][i].abs())));
            pl[1] = [0.0; LANES];
            err[1] = [0.0; LANES];
            (pl, err, splat3([0.0, 1.0, 0.0]))
        }
        InstanceShape::Mesh(_) => unreachable!("lane_material takes no mesh"),
    };

    // `RayTransform::point_with_error` by a translation, and the normal
    // (moved by the identity) made unit (`unit_or_zero`).
    let to_world = inst.to_world.affine.translation.to_array();
    let p_err: V8 = v8(|a| {
        f8(|i| (gamma(3) + 1.0) * err[a][i] + gamma(3) * (pl[a][i].abs() + to_world[a].abs()))
    });
    let p0 = identity_times(&pl);
    let p: V8 = v8(|a| f8(|i| p0[a][i] + to_world[a]));
    let n0 = identity_times(&ngl);
    let n2 = dot(&n0, &n0);
    let r = f8(|i| 1.0 / n2[i].sqrt());
    let unit = m8(|i| (r[i] > 0.0) & finite_by_difference(r[i]));
    let ng: V8 = v8(|a| f8(|i| sel(unit[i], n0[a][i] * r[i], 0.0)));

    // `shade`: the normal facing the ray's side (the shading normal is the
    // geometric one), and the local terms.
    let facing = dot(d, &ng);
    let front = m8(|i| facing[i] < 0.0);
    let nf: V8 = v8(|a| f8(|i| sel(front[i], ng[a][i], -ng[a][i])));
    let emission = m.emission.to_array();
    out.local = v8(|a| f8(|i| sel(front[i], emission[a], 0.0)));
    let lit = m.is_lit() && scene.shadows;
    let needs_albedo = lit || (m.ambient > 0.0 && scene.ambient_light != Vec3::ZERO);
    let base: V8 = if !needs_albedo {
        [[0.0; LANES]; 3]
    } else {
        // `albedo`: the colour or checker, times the vertex colour (white).
        match m.albedo {
            Albedo::Solid(c) => splat3([c.x * 1.0, c.y * 1.0, c.z * 1.0]),
            Albedo::Checker { size, a: ca, b: cb } => {
                let mut even = [0u32; LANES];
                for (i, e) in even.iter_mut().enumerate() {
                    let x = scene.origin.x + p[0][i] as f64;
                    let z = scene.origin.z + p[2][i] as f64;
                    let cell = isa
                        .floor_i64(x / size)
                        .wrapping_add(isa.floor_i64(z / size));
                    *e = ((cell.rem_euclid(2) == 0) as u32).wrapping_neg();
                }
                let (ca, cb) = (ca.to_array(), cb.to_array());
                v8(|a| f8(|i| sel(even[i], ca[a] * 1.0, cb[a] * 1.0)))
            }
        }
    };
    if m.ambient > 0.0 {
        let ia = scene.ambient_light.to_array();
        for (a, local) in out.local.iter_mut().enumerate() {
            *local = f8(|i| local[i] + m.ambient * base[a][i] * ia[a]);
        }
    }
    let kd = m.diffuse * FRAC_1_PI;
    let diffuse: V8 = v8(|a| f8(|i| kd * base[a][i]));

    // `RayOrigins::new`: the offset along the (outward) geometric normal.
    let dist = f8(|i| {
        ng[0][i].abs() * p_err[0][i] + ng[1][i].abs() * p_err[1][i] + ng[2][i].abs() * p_err[2][i]
    });
    let offset: V8 = v8(|a| f8(|i| dist[i] * ng[a][i]));

    out.asked = if lit { scene.lights.len() } else { 0 };
    if lit {
        for (light, lanes) in scene.lights.iter().zip(&mut out.lights) {
            light_lanes(isa, m, light, d, &p, &ng, &nf, &offset, &diffuse, lanes);
        }
    }

    // Reflection and refraction.
    let transmits = m.transmit != Vec3::ZERO;
    let mut kr = splat3(m.reflect.to_array());
    let mut kt = splat3(m.transmit.to_array());
    let mut refracts: M8 = [0; LANES];
    let mut t_dir = [[0.0; LANES]; 3];
    let cos_d = dot(d, &nf);
    out.tir = 0;
    if m.fresnel || transmits {
        let inv_ior = 1.0 / m.ior;
        let eta = f8(|i| sel(front[i], inv_ior, m.ior));
        // Lanes under total internal reflection.
        let mut tir: M8 = [0; LANES];
        if transmits {
            // `refract`.
            let cos_i = f8(|i| (-cos_d[i]).min(1.0));
            let sin2_t = f8(|i| eta[i] * eta[i] * (1.0 - cos_i[i] * cos_i[i]).max(0.0));
            tir = m8(|i| sin2_t[i] >= 1.0);
            refracts = m8(|i| tir[i] == 0);
            let cos_t = f8(|i| (1.0 - sin2_t[i]).sqrt());
            let k = f8(|i| eta[i] * cos_i[i] - cos_t[i]);
            let v: V8 = v8(|a| f8(|i| eta[i] * d[a][i] + k[i] * nf[a][i]));
            let len2 = dot(&v, &v);
            let len = f8(|i| len2[i].sqrt());
            t_dir = v8(|a| f8(|i| v[a][i] / len[i]));
            out.tir = bits(isa, &tir);
        }
        if m.fresnel {
            let f = f8(|i| fresnel(-cos_d[i], eta[i]));
            // Under total internal reflection, F = 1 and kt goes (below).
            kr = v8(|a| f8(|i| sel(tir[i], kr[a][i], kr[a][i] * f[i])));
            kt = v8(|a| f8(|i| kt[a][i] * (1.0 - f[i])));
        } else {
            // kt's share is reflected under total internal reflection.
            kr = v8(|a| f8(|i| sel(tir[i], kr[a][i] + kt[a][i], kr[a][i])));
        }
        kt = v8(|a| f8(|i| sel(tir[i], 0.0, kt[a][i])));
    }
    let nonzero = |k: &V8| m8(|i| !((k[0][i] == 0.0) & (k[1][i] == 0.0) & (k[2][i] == 0.0)));
    let reflected = bits(isa, &nonzero(&kr));
    let kt_nonzero = nonzero(&kt);
    let refracted = bits(isa, &m8(|i| (refracts[i] & kt_nonzero[i]) != 0));
    out.reflected.mask = reflected;
    out.refracted.mask = refracted;
    if reflected != 0 {
        // `reflect`.
        let r: V8 = v8(|a| f8(|i| d[a][i] - 2.0 * cos_d[i] * nf[a][i]));
        out.reflected.origin = toward(&p, &ng, &offset, &r);
        out.reflected.dir = r;
        out.reflected.weight = kr;
    }
    if refracted != 0 {
        out.refracted.origin = toward(&p, &ng, &offset, &t_dir);
        out.refracted.dir = t_dir;
        out.refracted.weight = kt;
    }
}

/// One light's shadow queries for the eight lanes: `shade`'s loop body,
/// lane by lane. `ng` is the outward geometric normal (the origins' side
/// is taken against it), `nf` the normal facing the ray.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn light_lanes(
    isa: impl Simd,
    m: &Material,
    light: &Light<Vec3A>,
    d: &V8,
    p: &V8,
    ng: &V8,
    nf: &V8,
    offset: &V8,
    diffuse: &V8,
    out: &mut LightLanes,
) {
    // The direction to the light, what it brings, and (spot lights) the
    // lanes outside its cone.
    let (wi, e, unlit): (V8, V8, M8) = match *light {
        Light::Directional {
            direction,
            irradiance,
        } => {
            let wi = splat3((-direction).to_array());
            out.t_max = f32::INFINITY;
            out.dir = wi;
            (wi, splat3(irradiance.to_array()), [0; LANES])
        }
        Light::Point {
            position,
            intensity,
        } => {
            let (v, r2, wi) = to_light(position, p);
            let intensity = intensity.to_array();
            let e = v8(|a| f8(|i| intensity[a] / r2[i]));
            out.t_max = SHADOW_END;
            out.dir = v;
            (wi, e, [0; LANES])
        }
        Light::Spot {
            position,
            direction,
            intensity,
            cos_inner,
            cos_outer,
        } => {
            let (v, r2, wi) = to_light(position, p);
            let dir = direction.to_array();
            // `direction.dot(-wi)`.
            let c = f8(|i| dir[0] * -wi[0][i] + dir[1] * -wi[1][i] + dir[2] * -wi[2][i]);
            let f = f8(|i| ((c[i] - cos_outer) / (cos_inner - cos_outer)).clamp(0.0, 1.0));
            let s = f8(|i| f[i] * f[i] / r2[i]);
            let intensity = intensity.to_array();
            let e = v8(|a| f8(|i| intensity[a] * s[i]));
            out.t_max = SHADOW_END;
            out.dir = v;
            (wi, e, m8(|i| f[i] == 0.0))
        }
    };
    // `ns . wi` and `ng . wi` are one product here: the facing shading
    // normal is the facing geometric one.
    let cos = dot(nf, &wi);
    let mut c: V8 = v8(|a| f8(|i| diffuse[a][i] * e[a][i] * cos[i]));
    if m.specular > 0.0 {
        let h0: V8 = v8(|a| f8(|i| wi[a][i] - d[a][i]));
        let len2 = dot(&h0, &h0);
        let len = f8(|i| len2[i].sqrt());
        let h = v8(|a| f8(|i| h0[a][i] / len[i]));
        let nh = dot(nf, &h);
        // One `powf` a lane: there is no vector form of it.
        let mut s = [0.0; LANES];
        for (s, nh) in s.iter_mut().zip(nh) {
            *s = m.specular * nh.max(0.0).powf(m.shininess);
        }
        c = v8(|a| f8(|i| c[a][i] + s[i] * e[a][i]));
    }
    let behind = m8(|i| cos[i] <= 0.0);
    let no_light = m8(|i| max_element(c[0][i], c[1][i], c[2][i]) <= 0.0);
    // The checks in `shade`'s order: outside the cone, behind, dark.
    let behind: M8 = m8(|i| behind[i] & !unlit[i] != 0);
    let dark: M8 = m8(|i| unlit[i] | (no_light[i] & !behind[i]) != 0);
    out.behind = bits(isa, &behind);
    out.dark = bits(isa, &dark);
    out.send = !(out.behind | out.dark);
    out.contribution = c;
    out.origin = toward(p, ng, offset, &wi);
}

/// `v = position - p`, its squared length and the unit direction
/// `v / |v|` (as `v * (1 / sqrt(r2))`) in each lane.
#[inline(always)]
fn to_light(position: Vec3A, p: &V8) -> (V8, F8, V8) {
    let q = position.to_array();
    let v = v8(|a| f8(|i| q[a] - p[a][i]));
    let r2 = dot(&v, &v);
    let inv = f8(|i| r2[i].sqrt().recip());
    let wi = v8(|a| f8(|i| v[a][i] * inv[i]));
    (v, r2, wi)
}
