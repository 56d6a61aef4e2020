//! Changes to a live structure after training (the six-bar's `Robot::set_*` for any
//! structure): stiffness of every cable or actuator, gravity, floor friction, and scripted
//! impulses on a node. Stiffness is written into the structure the state carries, so a
//! snapshot taken afterwards restores the changed body.

use super::{StructureRobot, StructureRobotError};
use crate::physics::{self, v3};
use rapier3d::prelude::*;

impl StructureRobot {
    /// Sets every cable's stiffness to `stiffness` on the live simulation (the six-bar's
    /// `k_pas`: one value for all its passive tendons, whatever each cable had before).
    pub fn set_passive_stiffness(&mut self, stiffness: f64) {
        for (c, member) in self
            .state
            .structure
            .cables
            .iter_mut()
            .zip(&mut self.members.cables)
        {
            c.stiffness = Some(stiffness);
            member.stiffness = stiffness;
        }
    }

    /// Sets every actuator's stiffness to `stiffness` on the live simulation (`k_act`).
    pub fn set_actuator_stiffness(&mut self, stiffness: f64) {
        for (a, member) in self
            .state
            .structure
            .actuators
            .iter_mut()
            .zip(&mut self.members.actuators)
        {
            a.stiffness = Some(stiffness);
            member.stiffness = stiffness;
        }
    }

    /// Changes gravity on the live simulation; the same value changes nothing.
    pub fn set_gravity(&mut self, gravity: f64) {
        let st = &mut self.state;
        physics::set_gravity(&mut st.world, &mut st.spec.simulation, gravity);
    }

    /// Changes the friction coefficient of the floor and of every bar on the live
    /// simulation; the same value changes nothing (rapier would mark the colliders modified).
    pub fn set_ground_friction(&mut self, friction: f64) {
        let st = &mut self.state;
        let (bars, floor) = (&st.bar_colliders, st.floor);
        physics::set_friction(&mut st.world, &mut st.spec.ground, bars, floor, friction);
    }

    /// An impulse (N s, world frame) on node `node`, applied at once to its bar's velocities:
    /// a scripted push. Errors on a node the structure does not have or a non-finite impulse.
    pub fn apply_node_impulse(
        &mut self,
        node: usize,
        impulse: [f64; 3],
    ) -> Result<(), StructureRobotError> {
        let nodes = self.state.structure.node_count();
        if node >= nodes {
            return Err(StructureRobotError::Perturbation(format!(
                "node must be in 0..{nodes}, got {node}"
            )));
        }
        if !impulse.iter().all(|x| x.is_finite()) {
            return Err(StructureRobotError::Perturbation(format!(
                "impulse must be finite, got ({}, {}, {})",
                impulse[0], impulse[1], impulse[2]
            )));
        }
        let bar = self
            .members
            .bars
            .iter()
            .position(|b| b.ends.contains(&node))
            .expect("every node ends a bar");
        self.read_nodes();
        let point = v3(self.position[node]);
        let body = &mut self.state.world.bodies[self.state.bars[bar]];
        body.apply_impulse_at_point(v3(impulse), point, true);
        self.read_nodes();
        Ok(())
    }
}
