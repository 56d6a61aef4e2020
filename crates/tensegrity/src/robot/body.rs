//! Reading and setting the bars' poses and velocities (`crate::body_state`): a perturbed copy
//! of a robot for Lyapunov exponents, set back near the reference it is compared with.

use rapier3d::prelude::*;

use super::{Robot, f3, v3};
use crate::body_state::{BarState, BodyState};

impl Robot {
    /// The bars' poses and velocities now (exact copies of rapier's f32 numbers).
    pub fn body_state(&self) -> BodyState {
        let bars = self.state.bars.map(|h| {
            let body = &self.state.world.bodies[h];
            let q = body.rotation();
            BarState {
                translation: f3(body.translation()),
                rotation: [q.x, q.y, q.z, q.w].map(f64::from),
                linvel: f3(body.linvel()),
                angvel: f3(body.angvel()),
            }
        });
        BodyState { bars }
    }

    /// Sets the bars' poses and velocities (rounded to rapier's f32), as a teleport: contacts
    /// are found anew at the next step. Setting the state the robot has changes nothing.
    pub fn set_body_state(&mut self, state: &BodyState) {
        for (bar, &h) in state.bars.iter().zip(&self.state.bars) {
            let body = &mut self.state.world.bodies[h];
            let [x, y, z, w] = bar.rotation.map(|c| c as Real);
            let rotation = Rotation::from_xyzw(x, y, z, w);
            body.set_translation(v3(bar.translation), true);
            // Not normalised again in f32: the robot's own quaternion keeps its bits (rapier's
            // are unit only to f32 rounding), and a displaced one is unit in f64 already.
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
        self.update_node_kinematics();
    }
}
