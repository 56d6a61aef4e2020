//! Reading and setting the bars' poses and velocities (`crate::body_state`): a perturbed copy
//! of a robot for Lyapunov exponents, set back near the reference it is compared with.

use super::Robot;
use crate::body_state::BodyState;
use crate::physics;

impl Robot {
    /// The bars' poses and velocities now (exact copies of rapier's f32 numbers).
    pub fn body_state(&self) -> BodyState {
        let bars = self
            .state
            .bars
            .map(|h| physics::bar_state(&self.state.world.bodies[h]));
        BodyState { bars }
    }

    /// Sets the bars' poses and velocities (rounded to rapier's f32), as a teleport: contacts
    /// are found anew at the next step. Setting the state the robot has changes nothing.
    pub fn set_body_state(&mut self, state: &BodyState) {
        for (bar, &h) in state.bars.iter().zip(&self.state.bars) {
            physics::set_bar_state(&mut self.state.world.bodies[h], bar);
        }
        self.update_node_kinematics();
    }
}
