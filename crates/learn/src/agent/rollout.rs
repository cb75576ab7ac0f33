//! One rollout of `T` steps from `B` environments, and its GAE advantages: what A2C and
//! PPO collect and learn from, and what curricula score levels with.

/// One rollout, laid out time-major: row `t * envs + i` is env `i` at step `t`.
#[derive(Debug, Clone)]
pub struct Rollout {
    pub steps: usize,
    pub envs: usize,
    pub obs_size: usize,
    /// `steps + 1` rows of observations: the last is where the next rollout starts.
    pub obs: Vec<f32>,
    /// Discrete actions: each row's index (unused for continuous ones).
    pub actions: Vec<u32>,
    /// Continuous actions: `action_dims` set-points per row, as drawn (the env clips
    /// them); empty for discrete ones.
    pub set_points: Vec<f32>,
    pub action_dims: usize,
    /// Log-probability of each action under the policy that chose it.
    pub log_probs: Vec<f32>,
    /// Critic values of `obs`, `steps + 1` rows.
    pub values: Vec<f32>,
    /// Rewards, with γ·V(final observation) already added on truncated steps.
    pub rewards: Vec<f32>,
    /// Whether the episode ended at this step (terminated or truncated).
    pub dones: Vec<bool>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
    /// A recurrent agent's hidden-state width (0 for a feedforward one), and each env's
    /// hidden state where the rollout began, `envs` rows of it.
    pub hidden_size: usize,
    pub initial_hidden: Vec<f32>,
}

impl Rollout {
    pub fn new(steps: usize, envs: usize, obs_size: usize) -> Rollout {
        let n = steps * envs;
        Rollout {
            steps,
            envs,
            obs_size,
            obs: vec![0.0; (steps + 1) * envs * obs_size],
            actions: vec![0; n],
            set_points: Vec::new(),
            action_dims: 0,
            log_probs: vec![0.0; n],
            values: vec![0.0; (steps + 1) * envs],
            rewards: vec![0.0; n],
            dones: vec![false; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
            hidden_size: 0,
            initial_hidden: Vec::new(),
        }
    }

    /// The rollout of a recurrent agent whose hidden state is `units` wide.
    pub fn with_memory(self, units: usize) -> Rollout {
        Rollout {
            hidden_size: units,
            initial_hidden: vec![0.0; self.envs * units],
            ..self
        }
    }

    /// The rollout of continuous actions of `dims` set-points.
    pub fn with_set_points(self, dims: usize) -> Rollout {
        Rollout {
            action_dims: dims,
            set_points: vec![0.0; self.steps * self.envs * dims],
            ..self
        }
    }

    /// Observation rows of step `t` (all envs).
    pub fn obs_at(&self, t: usize) -> &[f32] {
        let row = self.envs * self.obs_size;
        &self.obs[t * row..(t + 1) * row]
    }

    /// Writes `block`'s rows into this rollout's: `block` is a rollout of the same steps
    /// over envs `first..first + block.envs` of this one.
    pub fn copy_block(&mut self, block: &Rollout, first: usize) {
        let (envs, b) = (self.envs, block.envs);
        copy_rows(&mut self.obs, envs, &block.obs, b, first, self.obs_size);
        copy_rows(&mut self.actions, envs, &block.actions, b, first, 1);
        let d = self.action_dims;
        copy_rows(&mut self.set_points, envs, &block.set_points, b, first, d);
        copy_rows(&mut self.log_probs, envs, &block.log_probs, b, first, 1);
        copy_rows(&mut self.values, envs, &block.values, b, first, 1);
        copy_rows(&mut self.rewards, envs, &block.rewards, b, first, 1);
        copy_rows(&mut self.dones, envs, &block.dones, b, first, 1);
    }

    /// Generalised advantage estimation (Schulman et al. 2016). With λ = 1 this is the
    /// n-step return of A2C, bootstrapped with V of the last observation; `dones` cut the
    /// bootstrap (truncated steps already carry γ·V(final) in their reward).
    pub fn compute_advantages(&mut self, gamma: f32, lambda: f32) {
        let b = self.envs;
        for i in 0..b {
            let mut next_advantage = 0.0;
            for t in (0..self.steps).rev() {
                let k = t * b + i;
                let alive = if self.dones[k] { 0.0 } else { 1.0 };
                let next_value = self.values[(t + 1) * b + i];
                let delta = self.rewards[k] + gamma * next_value * alive - self.values[k];
                next_advantage = delta + gamma * lambda * alive * next_advantage;
                self.advantages[k] = next_advantage;
                self.returns[k] = next_advantage + self.values[k];
            }
        }
    }
}

/// Copies the time-major rows of `block` (`block_envs` envs per step, `width` values per
/// env) into those of envs `first..first + block_envs` of `all` (`all_envs` per step).
pub fn copy_rows<T: Copy>(
    all: &mut [T],
    all_envs: usize,
    block: &[T],
    block_envs: usize,
    first: usize,
    width: usize,
) {
    if width == 0 || block_envs == 0 {
        return;
    }
    for (t, rows) in block.chunks_exact(block_envs * width).enumerate() {
        let at = (t * all_envs + first) * width;
        all[at..at + rows.len()].copy_from_slice(rows);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_with_lambda_one_is_the_n_step_return() {
        let mut r = Rollout::new(3, 1, 1);
        r.rewards = vec![1.0, 1.0, 1.0];
        r.values = vec![0.0, 0.0, 0.0, 10.0];
        r.compute_advantages(0.5, 1.0);
        // 1 + 0.5 + 0.25 + 0.125 × 10
        assert!((r.returns[0] - 3.0).abs() < 1e-6);
        r.dones = vec![false, true, false];
        r.compute_advantages(0.5, 1.0);
        assert!((r.returns[0] - 1.5).abs() < 1e-6, "cut at the episode end");
        assert!(
            (r.returns[2] - 6.0).abs() < 1e-6,
            "bootstrapped from V = 10"
        );
    }

    #[test]
    fn blocks_land_on_their_envs_rows() {
        let mut all = Rollout::new(2, 3, 1);
        let mut block = Rollout::new(2, 2, 1);
        block.obs = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        block.rewards = vec![7.0, 8.0, 9.0, 10.0];
        all.copy_block(&block, 1);
        assert_eq!(all.obs, [0.0, 1.0, 2.0, 0.0, 3.0, 4.0, 0.0, 5.0, 6.0]);
        assert_eq!(all.rewards, [0.0, 7.0, 8.0, 0.0, 9.0, 10.0]);
    }
}
