//! `RenderScene`: the flat, read-only frame data every hot loop reads.
//!
//! Positions are relative to `origin` (the camera, a floating origin) and in
//! f32; the ECS world is never touched while rays are in flight. This is
//! the whole interface between the systems, which fill it in, and the
//! renderer, which only reads it.

use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3, Vec3A, Vec4};
use obvhs::aabb::Aabb;

use crate::geom::offset::{NormalTransform, RayTransform};
pub use crate::light::RenderLight;
use crate::material::{AlphaMode, Material};
/// The BVH layout the kernels walk, built by the systems from obvhs' CWBVH.
pub use crate::render::trace::node::Bvh8;

/// A mesh's bottom-level acceleration structure, built once per mesh and
/// shared by every instance of it.
#[derive(Debug)]
pub struct Blas {
    pub bvh: Bvh8,
    /// Triangle vertices in BVH primitive order (local space).
    pub triangles: Vec<[Vec3A; 3]>,
    /// Vertex normals in the same order, when the mesh has them.
    pub normals: Option<Vec<[Vec3A; 3]>>,
    /// Texture coordinates, sets 0 and 1, in the same order.
    pub uvs: [Option<Vec<[Vec2; 3]>>; 2],
    /// Vertex colours (RGB and alpha) in the same order.
    pub colors: Option<Vec<[Vec4; 3]>>,
    /// Material slot per triangle in the same order (`None`: all slot 0).
    pub slots: Option<Vec<u32>>,
    pub bounds: Aabb,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InstanceShape {
    Sphere {
        radius: f32,
    },
    Quad {
        half_x: f32,
        half_z: f32,
    },
    Plane,
    /// Index into `RenderScene::meshes`.
    Mesh(u32),
}

#[derive(Clone, Copy, Debug)]
pub struct Instance {
    pub shape: InstanceShape,
    /// Local to render space (world minus `origin`).
    pub to_world: RayTransform,
    pub to_local: RayTransform,
    /// Inverse transpose of `to_world`'s linear part, for normals.
    pub normal_to_world: NormalTransform,
    /// First of this instance's entries in `RenderScene::material_slots`.
    pub materials: u32,
    /// How many slots it has (at least 1).
    pub material_count: u32,
    /// Whether some slot's material decides per triangle hit whether the
    /// hit counts (back-face culling, alpha masks); without it every hit
    /// counts.
    pub filtered: bool,
}

/// Camera basis for CONVENTIONS' ray formula, scaled by the field of view:
/// `d = normalize(forward + (2s - 1) right + (1 - 2t) up)`.
#[derive(Clone, Copy, Debug)]
pub struct CameraRays {
    pub forward: Vec3A,
    /// `tan(vfov / 2) * (W / H) * r`.
    pub right: Vec3A,
    /// `tan(vfov / 2) * u`.
    pub up: Vec3A,
}

pub struct RenderScene {
    /// World position of render space's origin (the camera position).
    pub origin: DVec3,
    pub camera: CameraRays,
    /// Bounded instances first, in TLAS primitive order, then unbounded ones.
    pub instances: Vec<Instance>,
    /// How many of `instances` the TLAS holds.
    pub bounded_count: u32,
    pub tlas: Bvh8,
    pub meshes: Vec<Arc<Blas>>,
    pub materials: Vec<Material>,
    /// Per instance slot: an index into `materials`.
    pub material_slots: Vec<u32>,
    /// Lights with power, in render space (the plan drops the others).
    pub lights: Vec<RenderLight>,
    pub background: Vec3,
    pub ambient_light: Vec3,
    /// Whether the plan has a shadow wave: some lit surface and some light
    /// with power. Without it, shading asks no point-like light.
    pub shadows: bool,
    /// Emissive objects as area lights (empty unless the plan has an
    /// area-light wave: some lit surface and some emitter).
    pub area_lights: AreaLights,
    /// Shadow rays pass through transmissive surfaces, attenuated by kt
    /// (CONVENTIONS.md, the opt-in tinted shadows), instead of stopping.
    pub transmissive_shadows: bool,
    /// Whether the frame shades nothing but opaque surfaces under point-like
    /// lights: no blended material, no textured emitter, no area light
    /// ([`plain_shading`]). The wave loop then runs a build of shading
    /// without those paths.
    pub plain_shading: bool,
    /// Whether the meshes are too large for the caches
    /// ([`LANE_WALKS_TOGETHER_BYTES`]): then rays that leave a packet walk
    /// the BLASes' lower levels all together, so that their cache misses
    /// overlap (`trace::packet`).
    pub lane_walks_together: bool,
}

/// Whether a frame of these materials and area lights needs none of
/// shading's paths for blended surfaces, textured emitters and area
/// lights: [`RenderScene::plain_shading`].
pub fn plain_shading(materials: &[Material], area_lights: &AreaLights) -> bool {
    area_lights.lights.is_empty()
        && materials.iter().all(|m| {
            m.alpha_mode != AlphaMode::Blend && (m.emission_texture.is_none() || !m.emits())
        })
}

/// BLAS bytes (nodes and triangles, over all meshes) from which
/// [`RenderScene::lane_walks_together`] is set. Below it the nodes and
/// triangles a walk reads stay in the caches, and there are no misses to
/// overlap.
pub const LANE_WALKS_TOGETHER_BYTES: usize = 8 << 20;

impl Blas {
    /// The bytes a walk reads: nodes and triangles.
    pub fn walked_bytes(&self) -> usize {
        self.bvh.nodes.len() * size_of::<super::trace::node::Node8>()
            + self.triangles.len() * size_of::<[Vec3A; 3]>()
    }
}

/// One emitting primitive, in render space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EmitterShape {
    /// Ordered so that `(v1 - v0) x (v2 - v0)` points to the emitting side.
    Triangle([Vec3A; 3]),
    /// Emits outward.
    Sphere { center: Vec3A, radius: f32 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitter {
    pub shape: EmitterShape,
    /// Le (a textured emitter: its texture's mean over the triangle).
    pub radiance: Vec3,
}

impl Emitter {
    /// Surface area.
    pub fn area(&self) -> f32 {
        match self.shape {
            EmitterShape::Triangle([a, b, c]) => 0.5 * (b - a).cross(c - a).length(),
            EmitterShape::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
        }
    }

    fn bounds(&self) -> (Vec3A, Vec3A) {
        match self.shape {
            EmitterShape::Triangle([a, b, c]) => (a.min(b).min(c), a.max(b).max(c)),
            EmitterShape::Sphere { center, radius } => (center - radius, center + radius),
        }
    }
}

/// A node of an area light's binary BVH over its emitters: a leaf when
/// `count > 0` (emitters `first..first + count`), else an inner node whose
/// children are the next node and `first`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterNode {
    pub min: Vec3A,
    pub max: Vec3A,
    pub first: u32,
    pub count: u32,
    /// How many emitters lie below this node, from `start` on.
    pub size: u32,
    pub start: u32,
    /// The largest channel of any emitter's radiance below it.
    pub radiance_max: f32,
    /// Set when the node is one flat emitting patch.
    pub flat: Option<FlatPatch>,
}

/// A node whose emitters are triangles facing one way with one radiance:
/// seen wholly from its front and above a point's horizon, its projected
/// solid angle is Lambert's sum over its boundary alone (the shared inner
/// edges cancel), so a 10,000-triangle panel costs what its outline does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatPatch {
    /// The common unit normal of its emitting side.
    pub normal: Vec3A,
    /// The largest `normal . p` over its vertices; a point is in front of
    /// every triangle when `normal . x` exceeds it by `margin`.
    pub plane_max: f32,
    /// How far in front a point must be for the shared normal to hold for
    /// every triangle (their normals differ by rounding).
    pub margin: f32,
    pub radiance: Vec3,
    /// Total area.
    pub area: f32,
    /// Its boundary, collinear edges merged, wound as its triangles are:
    /// `AreaLights::edges[edges..edges + edge_count]`.
    pub edges: u32,
    pub edge_count: u32,
}

/// One emissive object: its emitters and their tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLight {
    /// Root in `AreaLights::nodes`.
    pub root: u32,
    /// Its emitters are `AreaLights::emitters[first..first + size]`.
    pub first: u32,
    /// How many emitters it has.
    pub size: u32,
}

/// How area lights are estimated at a hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AreaEstimator {
    /// The exact unoccluded irradiance times a ratio estimate of visibility
    /// (`render::emitters`): what `render` uses.
    #[default]
    Exact,
    /// Plain area sampling with the same shadow rays: points uniform over
    /// the light's area, each unoccluded one adding
    /// `Le cos cos' A / (r^2 n)`. A baseline to measure `Exact` against
    /// (benches/area_lights.rs); no scene or flag selects it.
    AreaSampling,
}

/// Every area light of a frame, flat.
#[derive(Clone, Debug, Default)]
pub struct AreaLights {
    pub lights: Vec<AreaLight>,
    pub emitters: Vec<Emitter>,
    pub nodes: Vec<EmitterNode>,
    /// Shadow rays per area light per lit hit (`light_samples`).
    pub samples: u32,
    /// The share of the bound at a hit below which a light, or a part of
    /// one, is skipped (`min_weight`): see `render::emitters`.
    pub cutoff: f32,
    pub estimator: AreaEstimator,
    /// Per emitter, in `emitters`' order: the running sum of its light's
    /// emitter areas (sampling by area within a light or a flat patch).
    pub area_sums: Vec<f32>,
    /// Boundary edges of flat patches.
    pub edges: Vec<[Vec3A; 2]>,
}

/// Emitters per leaf of an area light's tree.
const LEAF_SIZE: usize = 4;

/// How far apart (1 - cos) two triangles' normals may be and still count as
/// one flat patch: rounding of transformed f32 vertices, not modelling.
const FLAT_COS_TOLERANCE: f64 = 1e-9;

/// The fewest triangles a node needs for its flat patch to be stored (and
/// evaluated by its outline): smaller ones go triangle by triangle.
const MIN_PATCH: usize = 32;

/// A vertex by its exact bits: the same point in two triangles.
type VertexKey = [u32; 3];

/// A flat patch while the tree is built: its unmerged boundary.
struct Patch {
    normal: DVec3,
    radiance: Vec3,
    plane_max: f64,
    area: f64,
    /// Directed edges, wound as the triangles are; shared inner edges gone.
    boundary: Vec<[Vec3A; 2]>,
}

impl Patch {
    /// The union of two patches, if they are one patch: the same radiance,
    /// normals that agree, and no edge shared by more than two triangles.
    fn join(self, other: Patch) -> Option<Patch> {
        use std::collections::BTreeMap;
        if self.radiance != other.radiance
            || self.normal.dot(other.normal) < 1.0 - FLAT_COS_TOLERANCE
        {
            return None;
        }
        let key = |p: Vec3A| p.to_array().map(f32::to_bits);
        // Undirected edge -> net count along its lower-to-higher direction;
        // ordered, so the boundary (and sums over it) is the same in every
        // run.
        let mut net: BTreeMap<(VertexKey, VertexKey), (i32, [Vec3A; 2])> = BTreeMap::new();
        for [a, b] in self.boundary.into_iter().chain(other.boundary) {
            let (ka, kb) = (key(a), key(b));
            let (k, sign, ends) = if ka < kb {
                ((ka, kb), 1, [a, b])
            } else {
                ((kb, ka), -1, [b, a])
            };
            net.entry(k).or_insert((0, ends)).0 += sign;
        }
        let mut boundary = Vec::new();
        for (count, [lo, hi]) in net.into_values() {
            match count {
                0 => {}
                1 => boundary.push([lo, hi]),
                -1 => boundary.push([hi, lo]),
                // Two edges the same way: folded or non-manifold.
                _ => return None,
            }
        }
        Some(Patch {
            normal: self.normal,
            radiance: self.radiance,
            plane_max: self.plane_max.max(other.plane_max),
            area: self.area + other.area,
            boundary,
        })
    }
}

impl AreaLights {
    /// Adds one emissive object; `emitters` is reordered into its tree.
    pub fn push(&mut self, mut emitters: Vec<Emitter>) {
        if emitters.is_empty() {
            return;
        }
        let base = self.emitters.len();
        let root = self.nodes.len() as u32;
        let size = emitters.len() as u32;
        self.build(&mut emitters, base);
        let mut sum = 0.0;
        for e in &emitters {
            sum += e.area();
            self.area_sums.push(sum);
        }
        self.emitters.extend(emitters);
        self.lights.push(AreaLight {
            root,
            first: base as u32,
            size,
        });
    }

    /// The flat patch of a leaf's `items`, if they are one: triangles of
    /// one radiance whose normals agree, with a manifold boundary.
    fn leaf_patch(items: &[Emitter]) -> Option<Patch> {
        let first = items.first()?;
        let mut patch: Option<Patch> = None;
        for e in items {
            let EmitterShape::Triangle(t) = e.shape else {
                return None;
            };
            let [a, b, c] = t.map(|p| p.as_dvec3());
            let normal = (b - a).cross(c - a).normalize_or_zero();
            if normal == DVec3::ZERO || e.radiance != first.radiance {
                return None;
            }
            let one = Patch {
                normal,
                radiance: e.radiance,
                plane_max: [a, b, c]
                    .map(|p| normal.dot(p))
                    .into_iter()
                    .fold(f64::MIN, f64::max),
                area: e.area() as f64,
                boundary: vec![[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]],
            };
            patch = Some(match patch {
                None => one,
                Some(p) => p.join(one)?,
            });
        }
        patch
    }

    /// Stores `patch` (the flat patch of a node with bounds `min`, `max`)
    /// with its collinear boundary edges merged.
    fn store_patch(&mut self, patch: &Patch, min: Vec3A, max: Vec3A) -> Option<FlatPatch> {
        use std::collections::HashMap;
        let boundary = &patch.boundary;
        let key = |p: Vec3A| p.to_array().map(f32::to_bits);
        let mut out_of: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
        let mut into: HashMap<[u32; 3], usize> = HashMap::new();
        for (i, [a, b]) in boundary.iter().enumerate() {
            out_of.entry(key(*a)).or_default().push(i);
            *into.entry(key(*b)).or_default() += 1;
        }
        let straight = |e: &[Vec3A; 2], f: &[Vec3A; 2]| {
            let (u, v) = ((e[1] - e[0]).as_dvec3(), (f[1] - f[0]).as_dvec3());
            u.dot(v) > 0.0 && u.cross(v).length() <= 1e-7 * u.length() * v.length()
        };
        // The edge that continues `e` straight on, where its end is a plain
        // point of the outline (one edge in, one out).
        let next = |e: &[Vec3A; 2]| -> Option<usize> {
            let k = key(e[1]);
            match (out_of.get(&k).map(Vec::as_slice), into.get(&k)) {
                (Some(&[f]), Some(1)) if straight(e, &boundary[f]) => Some(f),
                _ => None,
            }
        };
        let mut continued = vec![false; boundary.len()];
        for e in boundary {
            if let Some(f) = next(e) {
                continued[f] = true;
            }
        }
        let mut merged = Vec::new();
        for (i, e) in boundary.iter().enumerate() {
            if continued[i] {
                continue;
            }
            let mut end = *e;
            let mut steps = 0;
            while let Some(f) = next(&end) {
                end = boundary[f];
                steps += 1;
                if steps > boundary.len() {
                    return None;
                }
            }
            merged.push([e[0], end[1]]);
        }
        if merged.is_empty() {
            return None;
        }
        let edges = self.edges.len() as u32;
        self.edges.extend(merged);
        let extent = (max - min).length();
        Some(FlatPatch {
            normal: patch.normal.as_vec3a(),
            plane_max: patch.plane_max as f32,
            margin: 1e-4 * extent + 4.0 * f32::EPSILON * max.abs().max(min.abs()).max_element(),
            radiance: patch.radiance,
            area: patch.area as f32,
            edges,
            edge_count: self.edges.len() as u32 - edges,
        })
    }

    /// Builds the subtree over `items` (to be stored from `base` on) by
    /// median splits on the widest centroid axis; returns the subtree's
    /// flat patch, if it is one (found bottom up, so each level costs its
    /// boundaries, not its triangles).
    fn build(&mut self, items: &mut [Emitter], base: usize) -> Option<Patch> {
        let (mut min, mut max) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        let (mut cmin, mut cmax) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        let mut radiance_max = 0.0f32;
        for e in items.iter() {
            let (lo, hi) = e.bounds();
            min = min.min(lo);
            max = max.max(hi);
            let c = (lo + hi) * 0.5;
            cmin = cmin.min(c);
            cmax = cmax.max(c);
            radiance_max = radiance_max.max(e.radiance.max_element());
        }
        let index = self.nodes.len();
        self.nodes.push(EmitterNode {
            min,
            max,
            first: base as u32,
            count: items.len() as u32,
            size: items.len() as u32,
            start: base as u32,
            radiance_max,
            // A leaf is cheaper triangle by triangle (its samples share
            // each triangle's set-up): only inner nodes get a patch.
            flat: None,
        });
        if items.len() <= LEAF_SIZE {
            return Self::leaf_patch(items);
        }
        let extent = cmax - cmin;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = items.len() / 2;
        let key = |e: &Emitter| {
            let (lo, hi) = e.bounds();
            (lo + hi)[axis]
        };
        items.select_nth_unstable_by(mid, |a, b| key(a).total_cmp(&key(b)));
        let (left, right) = items.split_at_mut(mid);
        let left = self.build(left, base);
        let right_index = self.nodes.len() as u32;
        let right = self.build(right, base + mid);
        let patch = match (left, right) {
            (Some(l), Some(r)) => l.join(r),
            _ => None,
        };
        let flat = patch
            .as_ref()
            .filter(|_| items.len() >= MIN_PATCH)
            .and_then(|p| self.store_patch(p, min, max));
        let node = &mut self.nodes[index];
        node.first = right_index;
        node.count = 0;
        node.flat = flat;
        patch
    }
}
