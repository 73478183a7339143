//! A RON scene's `animation` section: tracks checked key by key and
//! resolved to the entities they drive.

use std::collections::HashMap;

use glam::{DQuat, DVec3, EulerRot};
use hecs::Entity;

use super::format::*;
use super::locate::Locus;
use super::validate::Validator;
use crate::error::Result;
use crate::scene::animation::{Animation, Interpolation, Keys, Property, Target, Track};
use crate::scene::limits::{MAX_FRAMES, frame_count};

impl Validator<'_> {
    pub fn animation(
        &self,
        a: &AnimationDesc,
        camera: Entity,
        lights: &[Entity],
        objects: &HashMap<String, Entity>,
    ) -> Result<Animation> {
        let top = Locus::Section("animation");
        let fps = self.finite(top, "fps", a.fps.unwrap_or(24.0))?;
        if !(fps > 0.0) {
            return Err(self.err(top, "fps", format!("{fps} must be > 0")));
        }
        let mut tracks = Vec::with_capacity(a.tracks.len());
        let mut last_time = 0.0f64;
        for (i, t) in a.tracks.iter().enumerate() {
            let l = Locus::Track(i);
            let (target, what) = match &t.target {
                TargetDesc::Object(name) => {
                    let e = objects.get(name).ok_or_else(|| {
                        self.err(l, "target", format!("no object named \"{name}\""))
                    })?;
                    (Target::Transform(*e), format!("object \"{name}\""))
                }
                TargetDesc::Light(k) => {
                    let e = lights.get(*k).ok_or_else(|| {
                        self.err(
                            l,
                            "target",
                            format!("no light {k} ({} lights)", lights.len()),
                        )
                    })?;
                    (Target::Light(*e), format!("light {k}"))
                }
                TargetDesc::Camera => (Target::Camera(camera), "camera".to_string()),
            };
            let property = match t.property {
                PropertyDesc::Translation => Property::Translation,
                PropertyDesc::Rotation => Property::Rotation,
                PropertyDesc::Scale => Property::Scale,
                PropertyDesc::LookAt => Property::LookAt,
                PropertyDesc::Vfov => Property::Vfov,
            };
            let allowed = match target {
                Target::Transform(_) => matches!(
                    property,
                    Property::Translation | Property::Rotation | Property::Scale
                ),
                Target::Light(_) => matches!(property, Property::Translation | Property::Rotation),
                Target::Camera(_) => matches!(
                    property,
                    Property::Translation | Property::LookAt | Property::Vfov
                ),
            };
            if !allowed {
                return Err(self.err(
                    l,
                    "property",
                    format!("{what} cannot be animated by {:?}", t.property),
                ));
            }
            if t.keys.is_empty() {
                return Err(self.err(l, "keys", "a track needs at least one key"));
            }
            let mut times = Vec::with_capacity(t.keys.len());
            for (k, (time, _)) in t.keys.iter().enumerate() {
                let time = self.finite(l, "keys", *time)?;
                if let Some(&prev) = times.last()
                    && !(time > prev)
                {
                    return Err(self.err(
                        l,
                        "keys",
                        format!("key {k} time {time} does not follow {prev}: times must increase"),
                    ));
                }
                times.push(time);
            }
            last_time = last_time.max(*times.last().expect("non-empty"));
            let vec3 = |v: &KeyValueDesc, k: usize| -> Result<DVec3> {
                match v {
                    KeyValueDesc::Vec3(p) => self.vec3(l, "keys", *p),
                    KeyValueDesc::Scalar(_) => Err(self.err(
                        l,
                        "keys",
                        format!("key {k}: {:?} needs a triple (x, y, z)", t.property),
                    )),
                }
            };
            let keys = match property {
                Property::Vfov => Keys::Scalar(
                    t.keys
                        .iter()
                        .enumerate()
                        .map(|(k, (_, v))| match v {
                            KeyValueDesc::Scalar(x) => {
                                let x = self.finite(l, "keys", *x)?;
                                if x > 0.0 && x < 180.0 {
                                    Ok(x)
                                } else {
                                    Err(self.err(
                                        l,
                                        "keys",
                                        format!("key {k}: vfov {x} must be in (0, 180)"),
                                    ))
                                }
                            }
                            KeyValueDesc::Vec3(_) => {
                                Err(self.err(l, "keys", format!("key {k}: Vfov needs a number")))
                            }
                        })
                        .collect::<Result<_>>()?,
                ),
                Property::Rotation => Keys::Quat(
                    t.keys
                        .iter()
                        .enumerate()
                        .map(|(k, (_, v))| {
                            let r = vec3(v, k)?;
                            Ok(DQuat::from_euler(
                                EulerRot::ZYX,
                                r.z.to_radians(),
                                r.y.to_radians(),
                                r.x.to_radians(),
                            ))
                        })
                        .collect::<Result<_>>()?,
                ),
                _ => Keys::Vec3(
                    t.keys
                        .iter()
                        .enumerate()
                        .map(|(k, (_, v))| vec3(v, k))
                        .collect::<Result<_>>()?,
                ),
            };
            if property == Property::Scale
                && let Keys::Vec3(v) = &keys
                && v.iter().any(|s| s.x == 0.0 || s.y == 0.0 || s.z == 0.0)
            {
                return Err(self.err(
                    l,
                    "keys",
                    "a zero scale component makes the object degenerate",
                ));
            }
            tracks.push(Track {
                name: format!("track {i} ({what} {:?})", t.property),
                target,
                property,
                interpolation: t.interpolation.unwrap_or(Interpolation::Linear),
                times,
                keys,
            });
        }
        let frames = match a.frames {
            Some((s, e)) => {
                if s >= e {
                    return Err(self.err(
                        top,
                        "frames",
                        format!("({s}, {e}) is empty: the end is exclusive"),
                    ));
                }
                (s, e)
            }
            None => {
                let count = frame_count(last_time, fps).ok_or_else(|| {
                    self.err(
                        top,
                        "fps",
                        format!(
                            "the last key at {last_time} s at {fps} frames per second is past the limit of {MAX_FRAMES} frames"
                        ),
                    )
                })?;
                (0, count)
            }
        };
        Ok(Animation {
            fps,
            frames,
            tracks,
        })
    }
}
