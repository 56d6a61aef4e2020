//! Reading and setting a structure's bar poses and velocities (`crate::body_state`), as
//! `Robot::body_state` does for the six-bar: a perturbed copy for Lyapunov exponents, set
//! back near the reference it is compared with.

use super::StructureRobot;
use crate::body_state::BarState;
use crate::physics;

impl StructureRobot {
    /// Every bar's pose and velocities now, in bar order (exact copies of rapier's f32
    /// numbers).
    pub fn bar_states(&self) -> Vec<BarState> {
        let st = &self.state;
        st.bars
            .iter()
            .map(|&h| physics::bar_state(&st.world.bodies[h]))
            .collect()
    }

    /// Sets every bar's pose and velocities (rounded to rapier's f32), as a teleport:
    /// contacts are found anew at the next step. Setting the state the robot has changes
    /// nothing.
    ///
    /// # Panics
    /// When `bars` is not one state per bar.
    pub fn set_bar_states(&mut self, bars: &[BarState]) {
        assert_eq!(bars.len(), self.state.bars.len(), "one state per bar");
        for (bar, &h) in bars.iter().zip(&self.state.bars) {
            physics::set_bar_state(&mut self.state.world.bodies[h], bar);
        }
        self.read_nodes();
    }
}
