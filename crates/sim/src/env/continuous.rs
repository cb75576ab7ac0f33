//! The env's entry points for continuous actions (`--actions continuous`), and the one
//! that takes an [`Action`] of either kind.

use super::{Env, Order, StepInfo, StepResult};
use crate::action::{Action, Actions, CONTINUOUS_ACTION_DIMS};
use crate::error::SimError;

impl Env {
    /// [`Env::step`] or [`Env::step_continuous`], whichever `action` is for.
    pub fn step_action(&mut self, action: Action) -> Result<StepResult<'_>, SimError> {
        match action {
            Action::Index(index) => self.step(index),
            Action::SetPoints(set_points) => self.step_continuous(&set_points),
        }
    }

    /// [`Env::step`] for continuous actions (`--actions continuous`): a point of [−1, 1]³
    /// ([`super::Setpoint::from_unit`]; values outside are clipped).
    pub fn step_continuous(&mut self, action: &[f32]) -> Result<StepResult<'_>, SimError> {
        let info = self.step_continuous_inner(action)?;
        Ok(self.step_result(info))
    }

    /// [`Env::step_continuous`] also copying the observation into `obs`.
    pub fn step_continuous_into(
        &mut self,
        action: &[f32],
        obs: &mut [f32],
    ) -> Result<StepInfo, SimError> {
        self.check_obs(obs)?;
        let info = self.step_continuous_inner(action)?;
        obs.copy_from_slice(&self.obs);
        Ok(info)
    }

    fn step_continuous_inner(&mut self, action: &[f32]) -> Result<StepInfo, SimError> {
        if self.config.rules().actions != Actions::Continuous {
            return Err(SimError::ActionKind {
                expected: "discrete",
                hint: "step (an action index)",
            });
        }
        let action: [f32; CONTINUOUS_ACTION_DIMS] =
            action.try_into().map_err(|_| SimError::BufferSize {
                name: "action",
                expected: CONTINUOUS_ACTION_DIMS,
                actual: action.len(),
            })?;
        Ok(self.step_order(Order::Unit(action)))
    }
}
