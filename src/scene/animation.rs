//! Keyframe animation: tracks that drive an entity's transform, a light's
//! position or direction, or the camera, sampled at a time in seconds.

use glam::{DQuat, DVec3};
use hecs::Entity;

/// How values between keys are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
pub enum Interpolation {
    /// The value of the last key at or before t.
    Step,
    /// Straight lines; slerp for rotations.
    Linear,
    /// Catmull-Rom through the keys (RON); glTF CUBICSPLINE uses its own
    /// tangents (see [`Keys::CubicSpline`]).
    Cubic,
}

/// What a track drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    Translation,
    Rotation,
    Scale,
    /// Camera only.
    LookAt,
    /// Camera only, degrees.
    Vfov,
}

/// The keyed values of a track.
#[derive(Clone, Debug, PartialEq)]
pub enum Keys {
    Vec3(Vec<DVec3>),
    Quat(Vec<DQuat>),
    Scalar(Vec<f64>),
    /// glTF CUBICSPLINE: per key (in-tangent, value, out-tangent), as
    /// vectors of 3 or 4 components (quaternions as xyzw).
    CubicSpline(Vec<[[f64; 4]; 3]>),
}

/// The value a track yields at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Vec3(DVec3),
    Quat(DQuat),
    Scalar(f64),
}

/// Where a track's value goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// An entity's `Transform` (objects and glTF nodes).
    Transform(Entity),
    /// A light entity: translation moves point and spot lights, rotation
    /// turns directional and spot lights from their loaded direction.
    Light(Entity),
    Camera(Entity),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// For messages: `track 2 (object "mirror" translation)`.
    pub name: String,
    pub target: Target,
    pub property: Property,
    pub interpolation: Interpolation,
    /// Strictly increasing key times, seconds.
    pub times: Vec<f64>,
    pub keys: Keys,
}

/// A scene's animation: its tracks, frame rate and default frame range.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    pub fps: f64,
    /// Default frames: `start..end` (end exclusive).
    pub frames: (u32, u32),
    pub tracks: Vec<Track>,
}

/// Frames per second of glTF animations: glTF keys are in seconds and name
/// no frame rate, so they are sampled at the common default of 24.
pub const GLTF_FPS: f64 = 24.0;

impl Animation {
    pub fn time_of(&self, frame: u32) -> f64 {
        frame as f64 / self.fps
    }

    /// A glTF clip of `duration` seconds as an animation: [`GLTF_FPS`],
    /// frames 0 to the one at or after its last key, inclusive; `None` when
    /// that is past [`crate::scene::limits::MAX_FRAMES`].
    pub fn gltf_clip(tracks: Vec<Track>, duration: f64) -> Option<Self> {
        Some(Self {
            fps: GLTF_FPS,
            frames: (0, crate::scene::limits::frame_count(duration, GLTF_FPS)?),
            tracks,
        })
    }
}

/// Index of the key interval holding `t` and the position within it.
fn locate(times: &[f64], t: f64) -> (usize, f64) {
    if t <= times[0] || times.len() == 1 {
        return (0, 0.0);
    }
    let last = times.len() - 1;
    if t >= times[last] {
        return (last, 0.0);
    }
    // times[i] <= t < times[i + 1]
    let i = times.partition_point(|&k| k <= t) - 1;
    (i, (t - times[i]) / (times[i + 1] - times[i]))
}

fn catmull_rom(p0: f64, p1: f64, p2: f64, p3: f64, s: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    0.5 * ((2.0 * p1)
        + (-p0 + p2) * s
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * s2
        + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * s3)
}

/// Slerp along the shorter arc: `q` and `-q` are the same rotation.
pub fn slerp_shortest(a: DQuat, b: DQuat, s: f64) -> DQuat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    a.slerp(b, s).normalize()
}

impl Track {
    /// The track's value at time `t` (clamped to its first and last keys).
    pub fn sample(&self, t: f64) -> Value {
        let (i, s) = locate(&self.times, t);
        let n = self.times.len();
        let step = self.interpolation == Interpolation::Step || s == 0.0 || i + 1 >= n;
        match &self.keys {
            Keys::Vec3(v) => {
                if step {
                    return Value::Vec3(v[i]);
                }
                Value::Vec3(match self.interpolation {
                    Interpolation::Cubic => {
                        let p = |k: isize| v[k.clamp(0, n as isize - 1) as usize];
                        let (p0, p1, p2, p3) = (
                            p(i as isize - 1),
                            p(i as isize),
                            p(i as isize + 1),
                            p(i as isize + 2),
                        );
                        DVec3::new(
                            catmull_rom(p0.x, p1.x, p2.x, p3.x, s),
                            catmull_rom(p0.y, p1.y, p2.y, p3.y, s),
                            catmull_rom(p0.z, p1.z, p2.z, p3.z, s),
                        )
                    }
                    _ => v[i].lerp(v[i + 1], s),
                })
            }
            Keys::Quat(q) => {
                if step {
                    return Value::Quat(q[i]);
                }
                Value::Quat(slerp_shortest(q[i], q[i + 1], s))
            }
            Keys::Scalar(x) => {
                if step {
                    return Value::Scalar(x[i]);
                }
                Value::Scalar(match self.interpolation {
                    Interpolation::Cubic => {
                        let p = |k: isize| x[k.clamp(0, n as isize - 1) as usize];
                        catmull_rom(
                            p(i as isize - 1),
                            p(i as isize),
                            p(i as isize + 1),
                            p(i as isize + 2),
                            s,
                        )
                    }
                    _ => x[i] + (x[i + 1] - x[i]) * s,
                })
            }
            Keys::CubicSpline(k) => {
                let is_quat = self.property == Property::Rotation;
                let value = |v: [f64; 4]| {
                    if is_quat {
                        Value::Quat(DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize())
                    } else {
                        Value::Vec3(DVec3::new(v[0], v[1], v[2]))
                    }
                };
                if step {
                    return value(k[i][1]);
                }
                // glTF 2.0 spec, Appendix C: Hermite with tangents scaled
                // by the key interval.
                let dt = self.times[i + 1] - self.times[i];
                let (s2, s3) = (s * s, s * s * s);
                let mut out = [0.0; 4];
                for c in 0..4 {
                    let (p0, m0) = (k[i][1][c], k[i][2][c] * dt);
                    let (p1, m1) = (k[i + 1][1][c], k[i + 1][0][c] * dt);
                    out[c] = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
                        + (s3 - 2.0 * s2 + s) * m0
                        + (-2.0 * s3 + 3.0 * s2) * p1
                        + (s3 - s2) * m1;
                }
                value(out)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(interpolation: Interpolation, times: Vec<f64>, keys: Keys) -> Track {
        Track {
            name: "test".into(),
            target: Target::Camera(Entity::DANGLING),
            property: Property::Translation,
            interpolation,
            times,
            keys,
        }
    }

    #[test]
    fn linear_and_step_by_hand() {
        let keys = Keys::Vec3(vec![
            DVec3::ZERO,
            DVec3::new(2.0, 4.0, -6.0),
            DVec3::new(2.0, 0.0, 0.0),
        ]);
        let lin = track(Interpolation::Linear, vec![0.0, 1.0, 3.0], keys.clone());
        assert_eq!(lin.sample(0.25), Value::Vec3(DVec3::new(0.5, 1.0, -1.5)));
        assert_eq!(lin.sample(2.0), Value::Vec3(DVec3::new(2.0, 2.0, -3.0)));
        assert_eq!(lin.sample(-1.0), Value::Vec3(DVec3::ZERO)); // clamped
        assert_eq!(lin.sample(9.0), Value::Vec3(DVec3::new(2.0, 0.0, 0.0)));
        let step = track(Interpolation::Step, vec![0.0, 1.0, 3.0], keys);
        assert_eq!(step.sample(0.999), Value::Vec3(DVec3::ZERO));
        // At an exact key time the step takes that key's value.
        assert_eq!(step.sample(1.0), Value::Vec3(DVec3::new(2.0, 4.0, -6.0)));
        assert_eq!(step.sample(3.0), Value::Vec3(DVec3::new(2.0, 0.0, 0.0)));
    }

    #[test]
    fn catmull_rom_passes_through_keys_and_is_cubic_between() {
        let t = track(
            Interpolation::Cubic,
            vec![0.0, 1.0, 2.0, 3.0],
            Keys::Scalar(vec![0.0, 1.0, 8.0, 27.0]),
        );
        assert_eq!(t.sample(1.0), Value::Scalar(1.0));
        assert_eq!(t.sample(2.0), Value::Scalar(8.0));
        // Between keys 1 and 2 with neighbours 0 and 27: by hand,
        // 0.5 * (2 + (8 - 0) 0.5 + (0 - 5 + 32 - 27) 0.25 + (0 + 3 - 24 + 27) 0.125) = 3.375.
        assert_eq!(t.sample(1.5), Value::Scalar(3.375));
    }

    #[test]
    fn slerp_takes_the_short_way_across_the_double_cover() {
        let a = DQuat::IDENTITY;
        let b = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
        let t = track(
            Interpolation::Linear,
            vec![0.0, 1.0],
            Keys::Quat(vec![a, -b]),
        );
        // -b is the same 90-degree turn: halfway is 45 degrees, not 135.
        let Value::Quat(q) = t.sample(0.5) else {
            panic!()
        };
        let expect = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_4);
        assert!(q.dot(expect).abs() > 1.0 - 1e-12, "{q}");
    }

    #[test]
    fn gltf_cubic_spline_matches_hermite_by_hand() {
        // One component: p0 = 0, out-tangent 1; p1 = 1, in-tangent 0; dt = 2.
        let k = vec![
            [[0.0; 4], [0.0; 4], [1.0, 0.0, 0.0, 0.0]],
            [[0.0; 4], [1.0, 0.0, 0.0, 0.0], [0.0; 4]],
        ];
        let t = track(Interpolation::Cubic, vec![0.0, 2.0], Keys::CubicSpline(k));
        // s = 0.5: h00 = 0.5, h10 = 0.125, h01 = 0.5, h11 = -0.125;
        // 0.5*0 + 0.125*(1*2) + 0.5*1 + (-0.125)*0 = 0.75.
        let Value::Vec3(v) = t.sample(1.0) else {
            panic!()
        };
        assert!((v.x - 0.75).abs() < 1e-12, "{v}");
    }
}
