//! The animate system: samples every track at time t and writes the values
//! into the components they drive, before transforms are propagated.

use glam::DQuat;
use hecs::World;

use crate::light::Light;
use crate::scene::animation::{Animation, Property, Target, Value};
use crate::scene::components::{BaseLight, Camera, Transform};

/// Applies `animation` at time `t`. Returns whether anything changed, so a
/// sequence can reuse the previous frame when nothing did.
pub fn animate(world: &mut World, animation: &Animation, t: f64) -> bool {
    let mut changed = false;
    for track in &animation.tracks {
        let value = track.sample(t);
        match track.target {
            Target::Transform(e) => {
                let Ok(mut tr) = world.get::<&mut Transform>(e) else {
                    continue;
                };
                let before = *tr;
                match (track.property, value) {
                    (Property::Translation, Value::Vec3(v)) => tr.translation = v,
                    (Property::Scale, Value::Vec3(v)) => tr.scale = v,
                    (Property::Rotation, Value::Quat(q)) => tr.rotation = q,
                    _ => {}
                }
                changed |= *tr != before;
            }
            Target::Camera(e) => {
                let Ok(mut cam) = world.get::<&mut Camera>(e) else {
                    continue;
                };
                let before = *cam;
                match (track.property, value) {
                    (Property::Translation, Value::Vec3(v)) => cam.position = v,
                    (Property::LookAt, Value::Vec3(v)) => cam.look_at = v,
                    (Property::Vfov, Value::Scalar(v)) => cam.vfov_deg = v,
                    _ => {}
                }
                changed |= *cam != before;
            }
            Target::Light(e) => {
                let Ok(base) = world.get::<&BaseLight>(e).map(|b| b.0) else {
                    continue;
                };
                let Ok(mut light) = world.get::<&mut Light>(e) else {
                    continue;
                };
                let before = *light;
                let turn = |q: DQuat, d| q * d;
                match (&mut *light, track.property, value) {
                    (
                        Light::Point { position, .. } | Light::Spot { position, .. },
                        Property::Translation,
                        Value::Vec3(v),
                    ) => *position = v,
                    (Light::Directional { direction, .. }, Property::Rotation, Value::Quat(q)) => {
                        if let Light::Directional { direction: d0, .. } = base {
                            *direction = turn(q, d0).normalize();
                        }
                    }
                    (Light::Spot { direction, .. }, Property::Rotation, Value::Quat(q)) => {
                        if let Light::Spot { direction: d0, .. } = base {
                            *direction = turn(q, d0).normalize();
                        }
                    }
                    _ => {}
                }
                changed |= *light != before;
            }
        }
    }
    changed
}
