//! The rapier3d physics every tensegrity here shares, the six-bar's [`crate::Robot`] and any
//! structure's [`crate::structure::StructureRobot`]: the world's settings, capsule bars placed
//! from node coordinates, node kinematics, spring-damper tendon forces applied as each bar's
//! net force and torque, MuJoCo-style rolling friction, the divergence checks and touch
//! sensing. Everything works on slices of bars and nodes, so one code path serves any
//! topology; the six-bar's trajectories keep their bits through it (the digest test
//! `the_six_bars_trajectory_and_snapshot_keep_their_bits`).
//!
//! A bar's two nodes sit on its axis at the tips of its capsule: `ends[0]` at `+half` along
//! the body's z axis, `ends[1]` at `-half`.

use crate::body_state::BarState;
use crate::divergence::DivergenceReason;
use crate::spec::{GroundSpec, SimulationSpec};
use rapier3d::prelude::*;

pub(crate) fn v3(a: [f64; 3]) -> Vector {
    Vector::new(a[0] as Real, a[1] as Real, a[2] as Real)
}

pub(crate) fn f3(v: Vector) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

/// One bar's geometry and its nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BarShape {
    /// Its end nodes: `ends[0]` at `+length / 2` along the body's axis.
    pub ends: [usize; 2],
    /// Node-to-node length (the capsule's, caps included), m.
    pub length: f64,
    /// Capsule radius, m.
    pub radius: f64,
    /// Density, kg/m^3.
    pub density: f64,
}

/// An empty world with the spec's gravity, time step and solver settings.
pub(crate) fn new_world(sim: &SimulationSpec) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -(sim.gravity as Real));
    let ip = &mut world.integration_parameters;
    ip.dt = sim.timestep as Real;
    ip.num_solver_iterations = sim.solver_iterations as usize;
    ip.max_ccd_substeps = sim.ccd_substeps as usize;
    // Recycled contacts may report distances up to 5 cm stale; touch sensing needs fresh ones.
    ip.contact_recycling = false;
    // Benchmark statistics only (a walk over every contact bucket each step).
    world.physics_pipeline.counters.disable();
    world
}

/// Changes gravity on a live world and in its spec; the same value changes nothing.
pub(crate) fn set_gravity(world: &mut PhysicsWorld, sim: &mut SimulationSpec, gravity: f64) {
    if gravity == sim.gravity {
        return;
    }
    sim.gravity = gravity;
    world.gravity = Vector::new(0.0, 0.0, -(gravity as Real));
}

/// Changes the friction coefficient of every bar's collider and the floor's on a live world,
/// as the builders set both, and in the spec; the same value changes nothing (rapier would
/// mark the colliders modified).
pub(crate) fn set_friction(
    world: &mut PhysicsWorld,
    ground: &mut GroundSpec,
    bars: &[ColliderHandle],
    floor: ColliderHandle,
    friction: f64,
) {
    if friction == ground.friction {
        return;
    }
    ground.friction = friction;
    for &c in bars.iter().chain([&floor]) {
        world.colliders[c].set_friction(friction as Real);
    }
}

/// The floor (a half-space at z = 0) and the bars as capsules at `nodes`, lifted so that the
/// lowest capsule point is `height` above the floor; the floor is inserted first.
pub(crate) fn insert_floor_and_bars(
    world: &mut PhysicsWorld,
    ground: &GroundSpec,
    bars: &[BarShape],
    nodes: &[[f64; 3]],
    height: f64,
    floor_groups: InteractionGroups,
    bar_groups: impl Fn(usize) -> InteractionGroups,
) -> (ColliderHandle, Vec<RigidBodyHandle>, Vec<ColliderHandle>) {
    // Lowest capsule point over all bars, to place the structure `height` above the floor.
    let mut lowest = f64::INFINITY;
    for bar in bars {
        let (p, q) = (nodes[bar.ends[0]], nodes[bar.ends[1]]);
        let c = [0, 1, 2].map(|a| 0.5 * (p[a] + q[a]));
        let axis_z = (p[2] - q[2]) / bar.length;
        let cylinder_half = bar.length / 2.0 - bar.radius;
        lowest = lowest.min(c[2] - cylinder_half * axis_z.abs() - bar.radius);
    }
    let lift = height - lowest;

    let floor = world.insert_collider(
        ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
            .friction(ground.friction as Real)
            .restitution(ground.restitution as Real)
            .collision_groups(floor_groups)
            .build(),
        None,
    );
    let mut bodies = Vec::with_capacity(bars.len());
    let mut colliders = Vec::with_capacity(bars.len());
    for (b, bar) in bars.iter().enumerate() {
        let (p, q) = (nodes[bar.ends[0]], nodes[bar.ends[1]]);
        let c = [
            0.5 * (p[0] + q[0]),
            0.5 * (p[1] + q[1]),
            0.5 * (p[2] + q[2]) + lift,
        ];
        let axis = v3([p[0] - q[0], p[1] - q[1], p[2] - q[2]]).normalize();
        let pose = Pose::from_parts(v3(c), Rotation::from_rotation_arc(Vector::Z, axis));
        let body = RigidBodyBuilder::dynamic()
            .pose(pose)
            .can_sleep(false)
            .build();
        let cylinder_half = bar.length / 2.0 - bar.radius;
        let collider = ColliderBuilder::capsule_z(cylinder_half as Real, bar.radius as Real)
            .density(bar.density as Real)
            .friction(ground.friction as Real)
            .restitution(ground.restitution as Real)
            .collision_groups(bar_groups(b))
            .build();
        let (h, ch) = world.insert(body, collider);
        bodies.push(h);
        colliders.push(ch);
    }
    (floor, bodies, colliders)
}

/// Writes the nodes' positions and velocities from the bars' poses; `shape(b)` gives bar
/// `b`'s end nodes and half length.
pub(crate) fn read_nodes(
    world: &PhysicsWorld,
    bars: &[RigidBodyHandle],
    shape: impl Fn(usize) -> ([usize; 2], Real),
    position: &mut [[f64; 3]],
    velocity: &mut [[f64; 3]],
) {
    for (b, &h) in bars.iter().enumerate() {
        let ([i, j], half) = shape(b);
        let body = &world.bodies[h];
        let pose = body.position();
        let axis = pose.rotation * Vector::Z;
        let p = pose.translation + axis * half;
        let q = pose.translation - axis * half;
        position[i] = f3(p);
        position[j] = f3(q);
        velocity[i] = f3(body.velocity_at_point(p));
        velocity[j] = f3(body.velocity_at_point(q));
    }
}

/// Adds the force of a spring-damper between nodes i and j to `forces`.
#[inline]
pub(crate) fn add_tendon(
    position: &[[f64; 3]],
    velocity: &[[f64; 3]],
    forces: &mut [[f64; 3]],
    [i, j]: [usize; 2],
    stiffness: f64,
    damping: f64,
    rest: f64,
) {
    let (x, v) = (position, velocity);
    let d = [x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]];
    let length = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let e = [d[0] / length, d[1] / length, d[2] / length];
    let rate = (v[j][0] - v[i][0]) * e[0] + (v[j][1] - v[i][1]) * e[1] + (v[j][2] - v[i][2]) * e[2];
    // Tension (positive when stretched); it pulls i towards j and j towards i.
    let tension = stiffness * (length - rest) + damping * rate;
    for a in 0..3 {
        forces[i][a] += tension * e[a];
        forces[j][a] -= tension * e[a];
    }
}

/// Sets each bar's user force and torque to the net of its nodes' forces; `ends(b)` gives bar
/// `b`'s end nodes. Stops at the first bar with a non-finite force (`Err`).
pub(crate) fn apply_node_forces(
    world: &mut PhysicsWorld,
    bars: &[RigidBodyHandle],
    ends: impl Fn(usize) -> [usize; 2],
    position: &[[f64; 3]],
    forces: &[[f64; 3]],
) -> Result<(), DivergenceReason> {
    for (b, &h) in bars.iter().enumerate() {
        let [p, q] = ends(b);
        let (fp, fq) = (forces[p], forces[q]);
        if !fp.iter().chain(&fq).all(|f| f.is_finite()) {
            return Err(DivergenceReason::NonFiniteState);
        }
        let body = &mut world.bodies[h];
        let com = f3(body.center_of_mass());
        let (xp, xq) = (position[p], position[q]);
        let rp = [xp[0] - com[0], xp[1] - com[1], xp[2] - com[2]];
        let rq = [xq[0] - com[0], xq[1] - com[1], xq[2] - com[2]];
        let force = [fp[0] + fq[0], fp[1] + fq[1], fp[2] + fq[2]];
        let torque = [
            rp[1] * fp[2] - rp[2] * fp[1] + rq[1] * fq[2] - rq[2] * fq[1],
            rp[2] * fp[0] - rp[0] * fp[2] + rq[2] * fq[0] - rq[0] * fq[2],
            rp[0] * fp[1] - rp[1] * fp[0] + rq[0] * fq[1] - rq[1] * fq[0],
        ];
        body.reset_forces(false);
        body.reset_torques(false);
        body.add_force(v3(force), false);
        body.add_torque(v3(torque), false);
    }
    Ok(())
}

/// MuJoCo-style rolling and torsional friction at floor contacts, as user torques: at each
/// contact with normal force N, a torque of at most mu_roll N opposes the bar's angular
/// velocity tangent to the floor and at most mu_torsion N opposes its component along the
/// normal; each is capped so it cannot reverse that component within one step.
///
/// `floor_pairs` masks the bars whose floor pair was gated on during the last physics
/// step (bit `b`; bars from 32 on are always looked up); the others' pairs were filtered out
/// in that step (rapier keeps such a pair but clears it), so they hold no impulse.
pub(crate) fn apply_rolling_friction(
    world: &mut PhysicsWorld,
    floor: ColliderHandle,
    bars: &[RigidBodyHandle],
    bar_colliders: &[ColliderHandle],
    floor_pairs: u32,
    ground: &GroundSpec,
    dt: f64,
) {
    let (mu_roll, mu_torsion) = (ground.rolling_friction, ground.torsional_friction);
    for b in 0..bars.len() {
        if b < 32 && floor_pairs & (1 << b) == 0 {
            continue;
        }
        let Some(pair) = world.narrow_phase.contact_pair(floor, bar_colliders[b]) else {
            continue;
        };
        let normal_impulse: f64 = pair
            .solver_manifolds()
            .iter()
            .flat_map(|m| m.points.iter())
            .map(|p| f64::from(p.data.impulse))
            .sum();
        if normal_impulse <= 0.0 {
            continue;
        }
        let normal_force = normal_impulse / dt;
        let body = &mut world.bodies[bars[b]];
        let w = f3(body.angvel());
        let inertia = f64::from(
            body.mass_properties()
                .local_mprops
                .principal_inertia()
                .min_element(),
        );
        let cap = |omega: f64| (inertia * omega / dt).max(0.0);
        let spin = w[2];
        let rolling = [w[0], w[1], 0.0];
        let rolling_rate = (rolling[0] * rolling[0] + rolling[1] * rolling[1]).sqrt();
        let mut torque = [0.0; 3];
        if rolling_rate > 0.0 {
            let t = (mu_roll * normal_force).min(cap(rolling_rate));
            torque[0] -= t * rolling[0] / rolling_rate;
            torque[1] -= t * rolling[1] / rolling_rate;
        }
        if spin != 0.0 {
            let t = (mu_torsion * normal_force).min(cap(spin.abs()));
            torque[2] -= t * spin.signum();
        }
        body.add_torque(v3(torque), false);
    }
}

/// The first bar whose state is non-finite or faster than the spec allows.
pub(crate) fn check_bars(
    world: &PhysicsWorld,
    bars: &[RigidBodyHandle],
    sim: &SimulationSpec,
) -> Result<(), DivergenceReason> {
    for &h in bars {
        let body = &world.bodies[h];
        let (x, v, w) = (body.translation(), body.linvel(), body.angvel());
        if !(x.is_finite() && v.is_finite() && w.is_finite() && body.rotation().is_finite()) {
            return Err(DivergenceReason::NonFiniteState);
        }
        let speed = f64::from(v.length());
        if speed > sim.max_linear_speed {
            return Err(DivergenceReason::LinearSpeed { speed });
        }
        let spin = f64::from(w.length());
        if spin > sim.max_angular_speed {
            return Err(DivergenceReason::AngularSpeed { speed: spin });
        }
    }
    Ok(())
}

/// Sets `touch[node]` for every node with a floor contact of its bar within `threshold`, on
/// that node's side of the bar centre (the MuJoCo reference's rule); `ends(b)` gives bar `b`'s
/// end nodes. Touch flags of other nodes are left as they are.
pub(crate) fn sense_touch(
    world: &PhysicsWorld,
    floor: ColliderHandle,
    bar_colliders: &[ColliderHandle],
    ends: impl Fn(usize) -> [usize; 2],
    threshold: Real,
    touch: &mut [bool],
) {
    for (b, &bar) in bar_colliders.iter().enumerate() {
        let Some(pair) = world.narrow_phase.contact_pair(floor, bar) else {
            continue;
        };
        let bar_is_first = pair.collider1 == bar;
        for manifold in pair.manifolds() {
            for point in &manifold.points {
                if point.dist > threshold {
                    continue;
                }
                let local = if bar_is_first {
                    point.local_p1
                } else {
                    point.local_p2
                };
                touch[ends(b)[usize::from(local.z < 0.0)]] = true;
            }
        }
    }
}

/// Writes each cable's length to `r[k]` and its rate of change to `r[cables + k]`.
pub(crate) fn measure_cables(
    cables: impl ExactSizeIterator<Item = [usize; 2]>,
    position: &[[f64; 3]],
    velocity: &[[f64; 3]],
    r: &mut [f64],
) {
    let count = cables.len();
    for (k, [i, j]) in cables.enumerate() {
        let d = [0, 1, 2].map(|a| position[j][a] - position[i][a]);
        let length = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let rate = (0..3)
            .map(|a| (velocity[j][a] - velocity[i][a]) * d[a])
            .sum::<f64>()
            / length;
        r[k] = length;
        r[count + k] = rate;
    }
}

/// The bars' centre of mass, m, and each bar's spin about its own axis into `axial_spin`.
pub(crate) fn centre_of_mass(
    world: &PhysicsWorld,
    bars: &[RigidBodyHandle],
    axial_spin: &mut [f64],
) -> [f64; 3] {
    let mut com = [0.0; 3];
    let mut total_mass = 0.0;
    for (b, &h) in bars.iter().enumerate() {
        let body = &world.bodies[h];
        let m = f64::from(body.mass());
        let c = f3(body.center_of_mass());
        for a in 0..3 {
            com[a] += m * c[a];
        }
        total_mass += m;
        axial_spin[b] = f64::from(body.angvel().dot(body.rotation() * Vector::Z));
    }
    for a in 0..3 {
        com[a] /= total_mass;
    }
    com
}

/// Sets the bars' linear and angular damping (the settling phase's, then zero).
pub(crate) fn set_damping(
    world: &mut PhysicsWorld,
    bars: &[RigidBodyHandle],
    linear: f64,
    angular: f64,
) {
    for &h in bars {
        let body = &mut world.bodies[h];
        body.set_linear_damping(linear as Real);
        body.set_angular_damping(angular as Real);
    }
}

/// Refuses a world whose handles, the ones a robot indexes by, are not its own: the bars'
/// bodies, each bar's collider attached to its bar, and the floor. Bytes that decode but
/// break this (a forged or damaged snapshot; found by fuzzing) would panic at the first index.
pub(crate) fn check_handles(
    world: &PhysicsWorld,
    bars: &[RigidBodyHandle],
    bar_colliders: &[ColliderHandle],
    floor: ColliderHandle,
) -> Result<(), String> {
    let bad = |what: &str| Err(format!("{what} is not in its world"));
    if bars.len() != bar_colliders.len()
        || world.bodies.len() != bars.len()
        || world.colliders.len() != bars.len() + 1
    {
        return bad("a body or collider count");
    }
    for (&bar, &collider) in bars.iter().zip(bar_colliders) {
        if world.bodies.get(bar).is_none() {
            return bad("a bar's body");
        }
        match world.colliders.get(collider) {
            Some(c) if c.parent() == Some(bar) => {}
            _ => return bad("a bar's collider"),
        }
    }
    match world.colliders.get(floor) {
        Some(c) if c.parent().is_none() => Ok(()),
        _ => bad("the floor"),
    }
}

/// One bar's pose and velocities (exact copies of rapier's f32 numbers).
pub(crate) fn bar_state(body: &RigidBody) -> BarState {
    let q = body.rotation();
    BarState {
        translation: f3(body.translation()),
        rotation: [q.x, q.y, q.z, q.w].map(f64::from),
        linvel: f3(body.linvel()),
        angvel: f3(body.angvel()),
    }
}

/// Sets one bar's pose and velocities (rounded to rapier's f32), as a teleport; what the bar
/// has already is left untouched, so setting its own state changes nothing.
pub(crate) fn set_bar_state(body: &mut RigidBody, bar: &BarState) {
    let [x, y, z, w] = bar.rotation.map(|c| c as Real);
    let rotation = Rotation::from_xyzw(x, y, z, w);
    body.set_translation(v3(bar.translation), true);
    // Not normalised again in f32: the robot's own quaternion keeps its bits (rapier's are
    // unit only to f32 rounding), and a displaced one is unit in f64 already.
    if *body.rotation() != rotation {
        body.set_rotation(rotation, true);
    }
    let linvel = v3(bar.linvel);
    if body.linvel() != linvel {
        body.set_linvel(linvel, true);
    }
    let angvel = v3(bar.angvel);
    if body.angvel() != angvel {
        body.set_angvel(angvel, true);
    }
}
