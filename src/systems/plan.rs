//! Frame planning: decide from the scene which waves and lights exist at all,
//! so that nothing a scene does not need is computed.

use hecs::{Entity, World};

use crate::light::Light;
use crate::material::Material;
use crate::scene::components::{MaterialRef, MaterialSlots, Shape};

/// What this frame needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FramePlan {
    /// Some surface that an object uses is lit (kd or specular > 0) and
    /// some light has power: shadow rays exist.
    pub shadow_wave: bool,
    /// Some used material has kr != 0.
    pub reflection_wave: bool,
    /// Some used material has kt != 0.
    pub refraction_wave: bool,
    /// Lights with non-zero power, in a fixed order.
    pub lights: Vec<Entity>,
    /// Lights dropped because their power is zero.
    pub dark_lights: u32,
    /// Some used material emits.
    pub emission: bool,
    /// Some object other than an infinite plane emits and some used
    /// material is lit: area-light shadow rays exist.
    pub area_wave: bool,
    /// Materials referenced by at least one object.
    pub used_materials: Vec<Entity>,
}

pub fn plan_frame(world: &World) -> FramePlan {
    let mut used: Vec<Entity> = Vec::new();
    let mut emitter = false;
    for (shape, m, slots) in world
        .query::<(&Shape, &MaterialRef, Option<&MaterialSlots>)>()
        .iter()
    {
        let first = used.len();
        match slots {
            Some(s) => used.extend(&s.0),
            None => used.push(m.0),
        }
        emitter |= !matches!(shape, Shape::Plane)
            && used[first..]
                .iter()
                .any(|&e| world.get::<&Material>(e).is_ok_and(|m| m.emits()));
    }
    used.sort_by_key(|e| e.to_bits());
    used.dedup();

    let mut lights: Vec<Entity> = Vec::new();
    let mut dark_lights = 0;
    for (entity, light) in world.query::<(Entity, &Light)>().iter() {
        if light.power().max_element() > 0.0 {
            lights.push(entity);
        } else {
            dark_lights += 1;
        }
    }
    lights.sort_by_key(|e| e.to_bits());

    let mut plan = FramePlan {
        lights,
        dark_lights,
        ..Default::default()
    };
    for &m in &used {
        if let Ok(material) = world.get::<&Material>(m) {
            plan.reflection_wave |= material.reflects();
            plan.refraction_wave |= material.transmits();
            plan.shadow_wave |= material.is_lit() && !plan.lights.is_empty();
            plan.emission |= material.emits();
            plan.area_wave |= material.is_lit() && emitter;
        }
    }
    plan.used_materials = used;
    plan
}
