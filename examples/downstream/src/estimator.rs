//! A Monte-Carlo advantage estimator, registered from outside ltc-algos.
//!
//! `A_t = G_t − V(s_t)`, with `G_t = r_t + γ G_{t+1}` summed to the end of the episode inside the rollout: 0 after a
//! terminal state, `V(s_{t+1})` of the true next observation after a time-limit cut or at the rollout's end. The
//! value targets are `G_t`. (It equals GAE with λ = 1; it is written out here as a researcher's own estimator would
//! be.)

use ltc_core::{
    AdvantageEstimator, Advantages, CoreError, CoreResult, EstimatorEntry, EstimatorParams,
    RolloutView,
};

/// The name configs select it by.
pub const NAME: &str = "monte_carlo";

/// Monte-Carlo returns minus the value.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    /// Discount factor γ.
    pub gamma: f32,
}

impl AdvantageEstimator for MonteCarlo {
    fn name(&self) -> &str {
        NAME
    }

    fn estimate(&self, v: &RolloutView<'_>) -> CoreResult<Advantages> {
        let n = v.num_steps * v.num_envs;
        if [v.rewards.len(), v.values.len(), v.next_values.len(), v.terminated.len(), v.truncated.len()]
            .iter()
            .any(|&l| l != n)
        {
            return Err(CoreError::Shape(format!("rollout of {} × {}", v.num_steps, v.num_envs)));
        }
        let mut returns = vec![0.0f32; n];
        for e in 0..v.num_envs {
            let mut g = 0.0f32;
            for t in (0..v.num_steps).rev() {
                let i = t * v.num_envs + e;
                let last = t + 1 == v.num_steps;
                let tail = if v.terminated[i] {
                    0.0
                } else if v.truncated[i] || last {
                    v.next_values[i]
                } else {
                    g
                };
                g = v.rewards[i] + self.gamma * tail;
                returns[i] = g;
            }
        }
        let advantages = returns.iter().zip(v.values).map(|(g, v)| g - v).collect();
        Ok(Advantages { advantages, returns })
    }
}

fn build(p: &EstimatorParams) -> CoreResult<Box<dyn AdvantageEstimator>> {
    Ok(Box::new(MonteCarlo { gamma: p.gamma }))
}

/// The registry entry.
pub fn entry() -> EstimatorEntry {
    EstimatorEntry {
        name: NAME,
        description: "Monte-Carlo returns minus V (examples/downstream)",
        build,
    }
}

/// Registers [`entry`] with ltc-algos, so configs can select `monte_carlo`.
pub fn register() -> Result<(), ltc_core::ConfigError> {
    ltc_algos::register_estimator(entry())
}
