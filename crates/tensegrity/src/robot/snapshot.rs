//! Snapshots of a robot: its whole dynamic state as bytes, and a robot rebuilt from them that
//! continues bit-identically. Bytes from outside (a subject's initial states) are checked
//! before the robot indexes its world by them.

use super::{Robot, RobotError, RobotState};
use crate::contact_gate::{ContactGate, GateBudgets};
use crate::robot::{NodeKinematics, RobotSnapshot};
use crate::topology::NODE_COUNT;

impl Robot {
    /// Stores the whole dynamic state.
    pub fn snapshot(&self) -> RobotSnapshot {
        let bytes = bincode::serde::encode_to_vec(&self.state, bincode::config::standard())
            .expect("robot state always encodes");
        RobotSnapshot { bytes }
    }

    /// Rebuilds a robot from a snapshot; stepping it continues bit-identically.
    pub fn restore(snapshot: &RobotSnapshot) -> Result<Robot, RobotError> {
        let (state, _): (RobotState, usize) =
            bincode::serde::decode_from_slice(&snapshot.bytes, bincode::config::standard())
                .map_err(|e| RobotError::Snapshot(e.to_string()))?;
        state.spec.validate()?;
        state.check_handles()?;
        let groups = state
            .bar_colliders
            .map(|c| state.world.colliders[c].collision_groups());
        let decoded = ContactGate::decode(&groups, state.spec.simulation.bar_collisions);
        let mut state = state;
        // The pipeline is not part of a snapshot: a fresh one counts statistics again.
        state.world.physics_pipeline.counters.disable();
        let mut robot = Robot {
            state,
            nodes: NodeKinematics::default(),
            node_forces: [[0.0; 3]; NODE_COUNT],
            gate: decoded,
            gate_budgets: GateBudgets::default(),
        };
        if decoded.is_none() {
            // A snapshot from before contact gating: every pair on, the floor re-encoded.
            let ground = robot.state.ground;
            robot.state.world.colliders[ground].set_collision_groups(ContactGate::floor_groups());
            robot.set_contact_gating(true);
        }
        robot.update_node_kinematics();
        Ok(robot)
    }
}

impl RobotState {
    /// Refuses a state whose handles, the ones the robot indexes by, are not its world's: the
    /// bars' bodies, each bar's collider attached to its bar, and the floor. Bytes that decode but break
    /// this (a forged or damaged snapshot; found by fuzzing) would panic at the first index.
    fn check_handles(&self) -> Result<(), RobotError> {
        crate::physics::check_handles(&self.world, &self.bars, &self.bar_colliders, self.ground)
            .map_err(RobotError::Snapshot)
    }
}
