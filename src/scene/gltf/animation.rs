//! glTF animations: one clip's channels as tracks that drive the node
//! entities an import spawned.

use glam::{DQuat, DVec3};

use super::{GltfFile, Imported, accessors, err};
use crate::error::Result;
use crate::scene::animation::{Interpolation, Keys, Property, Target, Track};

/// The tracks of one of the file's animations (`name`, or the first),
/// driving the nodes spawned by `imported`, and its length in seconds.
/// `None` when the file has no animation.
pub fn gltf_animation(
    file: &GltfFile,
    imported: &mut Imported,
    name: Option<&str>,
) -> Result<Option<(Vec<Track>, f64)>> {
    let path = &file.path;
    let anim = match name {
        Some(n) => Some(
            file.doc
                .animations()
                .find(|a| a.name() == Some(n))
                .ok_or_else(|| {
                    let names: Vec<String> = file
                        .doc
                        .animations()
                        .map(|a| {
                            a.name()
                                .map_or_else(|| format!("#{}", a.index()), str::to_string)
                        })
                        .collect();
                    err(
                        path,
                        format!("no animation named \"{n}\" (has: {})", names.join(", ")),
                    )
                })?,
        ),
        None => file.doc.animations().next(),
    };
    let Some(anim) = anim else { return Ok(None) };
    let mut tracks = Vec::new();
    let mut duration = 0.0f64;
    for channel in anim.channels() {
        let node = channel.target().node();
        let Some(&entity) = imported.nodes.get(&node.index()) else {
            continue; // a node outside the rendered scene
        };
        let what = |s: &str| format!("animation channel {} {s}", channel.index());
        let sampler = channel.sampler();
        accessors::check(
            file,
            &sampler.input(),
            &what("times"),
            &accessors::KEY_TIMES,
        )?;
        let allowed = match channel.target().property() {
            gltf::animation::Property::Translation | gltf::animation::Property::Scale => {
                &accessors::TRANSLATION
            }
            gltf::animation::Property::Rotation => &accessors::ROTATION,
            gltf::animation::Property::MorphTargetWeights => &accessors::WEIGHTS,
        };
        accessors::check(file, &sampler.output(), &what("values"), allowed)?;
        let reader = channel.reader(|b| file.buffers.get(b.index()).map(|d| d.as_slice()));
        let times: Vec<f64> = reader
            .read_inputs()
            .ok_or_else(|| {
                err(
                    path,
                    format!("animation channel {} has no times", channel.index()),
                )
            })?
            .map(|t| t as f64)
            .collect();
        if times.is_empty()
            || times.windows(2).any(|w| !(w[1] > w[0]))
            || times.iter().any(|t| !t.is_finite())
        {
            return Err(err(
                path,
                format!(
                    "animation channel {}: key times must be finite and increasing",
                    channel.index()
                ),
            ));
        }
        duration = duration.max(*times.last().expect("non-empty"));
        let interpolation = channel.sampler().interpolation();
        let cubic = interpolation == gltf::animation::Interpolation::CubicSpline;
        let outputs = reader.read_outputs().ok_or_else(|| {
            err(
                path,
                format!("animation channel {} has no values", channel.index()),
            )
        })?;
        use gltf::animation::util::ReadOutputs;
        let (property, values): (Property, Vec<[f64; 4]>) = match outputs {
            ReadOutputs::Translations(it) => (
                Property::Translation,
                it.map(|v| [v[0] as f64, v[1] as f64, v[2] as f64, 0.0])
                    .collect(),
            ),
            ReadOutputs::Scales(it) => (
                Property::Scale,
                it.map(|v| [v[0] as f64, v[1] as f64, v[2] as f64, 0.0])
                    .collect(),
            ),
            ReadOutputs::Rotations(r) => (
                Property::Rotation,
                r.into_f32().map(|v| v.map(|c| c as f64)).collect(),
            ),
            ReadOutputs::MorphTargetWeights(_) => {
                imported.warnings.push(format!(
                    "{}: animation channel {} drives morph target weights, which are not applied",
                    path.display(),
                    channel.index()
                ));
                continue;
            }
        };
        let per_key = if cubic { 3 } else { 1 };
        if values.len() != times.len() * per_key
            || values
                .iter()
                .flatten()
                .any(|&c| !crate::scene::limits::in_range(c))
        {
            return Err(err(
                path,
                format!(
                    "animation channel {}: {} values for {} keys",
                    channel.index(),
                    values.len(),
                    times.len()
                ),
            ));
        }
        let keys = if cubic {
            Keys::CubicSpline(values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
        } else if property == Property::Rotation {
            Keys::Quat(
                values
                    .iter()
                    .map(|v| DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize())
                    .collect(),
            )
        } else {
            Keys::Vec3(
                values
                    .iter()
                    .map(|v| DVec3::new(v[0], v[1], v[2]))
                    .collect(),
            )
        };
        tracks.push(Track {
            name: format!(
                "glTF animation {} channel {}",
                anim.index(),
                channel.index()
            ),
            target: Target::Transform(entity),
            property,
            interpolation: match interpolation {
                gltf::animation::Interpolation::Step => Interpolation::Step,
                gltf::animation::Interpolation::Linear => Interpolation::Linear,
                gltf::animation::Interpolation::CubicSpline => Interpolation::Cubic,
            },
            times,
            keys,
        });
    }
    Ok(Some((tracks, duration)))
}
