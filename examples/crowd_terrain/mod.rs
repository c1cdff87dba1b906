//! `--terrain`: the crowd on uneven ground, a hill and a flight of steps, told to the runtime
//! as a [`Ground`] (the feet stand on it, the bodies follow it) and drawn as meshes.
//!
//! The ground is one function of the ground point, exact at the steps' edges (a height field
//! would round them into ramps between its samples); a game would answer from its terrain or a
//! physics engine's ray cast instead (`docs/feet.md`).

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy_motion_graph::plugin::Ground;
use bevy_motion_graph::surface::GroundPoint;

/// The hill: a bump `HILL_HEIGHT` m high, `HILL_WIDTH` m across (standard deviation), here.
const HILL_CENTRE: Vec2 = Vec2::new(-4.0, 6.0);
const HILL_HEIGHT: f32 = 0.9;
const HILL_WIDTH: f32 = 2.2;
/// The steps: `STEPS` steps of `RISE` m up along +x from `STEPS_FROM`, each `RUN` m deep, a
/// landing `LANDING` m long, and as many down; across z in `STEPS_Z`.
const STEPS_FROM: f32 = 3.0;
const STEPS: usize = 5;
const RISE: f32 = 0.15;
const RUN: f32 = 0.35;
const LANDING: f32 = 2.5;
const STEPS_Z: (f32, f32) = (-3.0, 9.0);

/// Where a ray from the camera first meets `ground` (the game's [`Ground`]; without one, the
/// plane y = 0): marched in 10 cm steps out to 200 m, then halved to well under a millimetre.
/// A click on the steps or the hill lands on them, not on the plane under them.
pub fn pick(ray: Ray3d, ground: Option<&Ground>) -> Option<Vec3> {
    let Some(ground) = ground else {
        let d = ray.intersect_plane(Vec3::ZERO, InfinitePlane3d::new(Vec3::Y))?;
        return Some(ray.get_point(d));
    };
    let above = |t: f32| {
        let p = ray.get_point(t);
        p.y - ground.0.ground_at(p.x, p.z).map_or(0.0, |g| g.height)
    };
    if above(0.0) <= 0.0 {
        return None;
    }
    let step = 0.1;
    let mut a = 0.0f32;
    while a < 200.0 {
        let b = a + step;
        if above(b) <= 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..20 {
                let m = 0.5 * (lo + hi);
                if above(m) > 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            return Some(ray.get_point(hi));
        }
        a = b;
    }
    None
}

/// The ground's height at `(x, z)`.
pub fn height(x: f32, z: f32) -> f32 {
    hill(x, z) + steps(x, z)
}

fn hill(x: f32, z: f32) -> f32 {
    let d2 = Vec2::new(x, z).distance_squared(HILL_CENTRE);
    HILL_HEIGHT * (-d2 / (2.0 * HILL_WIDTH * HILL_WIDTH)).exp()
}

fn steps(x: f32, z: f32) -> f32 {
    if !(STEPS_Z.0..=STEPS_Z.1).contains(&z) {
        return 0.0;
    }
    let up = ((x - STEPS_FROM) / RUN).floor() + 1.0;
    let top = STEPS_FROM + STEPS as f32 * RUN + LANDING;
    let down = STEPS as f32 - ((x - top) / RUN).floor();
    up.min(down).clamp(0.0, STEPS as f32) * RISE
}

/// The ground: the hill's slope for its normal, the steps flat.
pub fn ground() -> Ground {
    Ground::new(|x: f32, z: f32| {
        let h = hill(x, z);
        let k = -1.0 / (HILL_WIDTH * HILL_WIDTH);
        let (dx, dz) = (h * k * (x - HILL_CENTRE.x), h * k * (z - HILL_CENTRE.y));
        Some(GroundPoint {
            height: height(x, z),
            normal: Vec3::new(-dx, 1.0, -dz),
        })
    })
}

/// Spawns the hill's mesh and one box per step (the same heights the [`ground`] answers).
pub fn spawn(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
) {
    let grass = materials.add(StandardMaterial {
        base_color: Color::srgb(0.38, 0.5, 0.33),
        perceptual_roughness: 0.95,
        ..Default::default()
    });
    commands.spawn((
        Mesh3d(meshes.add(hill_mesh(HILL_CENTRE, 4.0 * HILL_WIDTH, 64))),
        MeshMaterial3d(grass),
    ));
    let stone = materials.add(StandardMaterial {
        base_color: Color::srgb(0.62, 0.6, 0.56),
        perceptual_roughness: 0.85,
        ..Default::default()
    });
    let depth = STEPS_Z.1 - STEPS_Z.0;
    let z = (STEPS_Z.0 + STEPS_Z.1) / 2.0;
    let top = STEPS_FROM + STEPS as f32 * RUN + LANDING;
    for i in 1..=STEPS {
        let h = i as f32 * RISE;
        // Step i up reaches from its front edge to the landing's far end's matching step.
        let (a, b) = (
            STEPS_FROM + (i - 1) as f32 * RUN,
            top + (STEPS - i + 1) as f32 * RUN,
        );
        commands.spawn((
            Mesh3d(meshes.add(Cuboid::new(b - a, RISE, depth))),
            MeshMaterial3d(stone.clone()),
            Transform::from_xyz((a + b) / 2.0, h - RISE / 2.0, z),
        ));
    }
}

/// A square grid of `n × n` cells, `size` m across about `centre`, at the hill's heights.
fn hill_mesh(centre: Vec2, size: f32, n: usize) -> Mesh {
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    let mut normals = Vec::with_capacity(positions.capacity());
    let step = size / n as f32;
    for r in 0..=n {
        for c in 0..=n {
            let x = centre.x - size / 2.0 + c as f32 * step;
            let z = centre.y - size / 2.0 + r as f32 * step;
            // Just above the flat floor, so the grass plane does not show through at the rim.
            positions.push([x, hill(x, z) + 0.002, z]);
            let e = 0.01;
            let dx = (hill(x + e, z) - hill(x - e, z)) / (2.0 * e);
            let dz = (hill(x, z + e) - hill(x, z - e)) / (2.0 * e);
            normals.push(Vec3::new(-dx, 1.0, -dz).normalize().to_array());
        }
    }
    let mut indices = Vec::with_capacity(n * n * 6);
    let at = |r: usize, c: usize| (r * (n + 1) + c) as u32;
    for r in 0..n {
        for c in 0..n {
            indices.extend([at(r, c), at(r + 1, c), at(r, c + 1)]);
            indices.extend([at(r, c + 1), at(r + 1, c), at(r + 1, c + 1)]);
        }
    }
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
    .with_inserted_indices(Indices::U32(indices))
}
