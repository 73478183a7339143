//! Transform propagation: each entity's `GlobalTransform` is its parents'
//! global transform times its own local `Transform`.

use std::collections::HashMap;

use hecs::{Entity, World};

use crate::scene::components::{GlobalTransform, Parent, Transform};

/// Writes `GlobalTransform` for every entity that has one and a `Transform`, walking
/// `Parent` links (hecs' `transform_hierarchy` example, without recursion).
pub fn propagate_transforms(world: &mut World) {
    let locals: HashMap<Entity, Transform> = world
        .query::<(Entity, &Transform)>()
        .iter()
        .map(|(e, t)| (e, *t))
        .collect();
    let parents: HashMap<Entity, Entity> = world
        .query::<(Entity, &Parent)>()
        .iter()
        .map(|(e, p)| (e, p.0))
        .collect();
    for (entity, global) in world.query_mut::<(Entity, &mut GlobalTransform)>() {
        let Some(local) = locals.get(&entity) else {
            continue;
        };
        let mut m = local.to_affine();
        let mut at = entity;
        // No chain is longer than the entity count; a cycle stops there.
        for _ in 0..locals.len() {
            let Some(parent) = parents.get(&at) else {
                break;
            };
            let Some(parent_local) = locals.get(parent) else {
                break;
            };
            m = parent_local.to_affine() * m;
            at = *parent;
        }
        global.0 = m;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};

    #[test]
    fn child_inherits_parent_transform() {
        let mut world = World::new();
        let parent = world.spawn((Transform {
            translation: DVec3::new(10.0, 0.0, 0.0),
            rotation: DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
            scale: DVec3::splat(2.0),
        },));
        let child = world.spawn((
            Transform {
                translation: DVec3::new(1.0, 0.0, 0.0),
                ..Default::default()
            },
            Parent(parent),
            GlobalTransform(glam::DAffine3::IDENTITY),
        ));
        propagate_transforms(&mut world);
        let g = world.get::<&GlobalTransform>(child).unwrap().0;
        // (1, 0, 0) scaled by 2 -> (2, 0, 0), rotated 90 deg about y -> (0, 0, -2), + (10, 0, 0).
        let p = g.transform_point3(DVec3::ZERO);
        assert!((p - DVec3::new(10.0, 0.0, -2.0)).length() < 1e-12, "{p}");
    }
}
