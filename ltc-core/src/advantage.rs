//! Advantage estimation: the [`AdvantageEstimator`] trait, GAE(γ, λ) as its first implementation, and a registry
//! that selects estimators by name from the config.
//!
//! A rollout is stored time-major: index `t * num_envs + e`. `next_values[i]` is the value of the true next
//! observation of transition `i` (the final observation on truncation), so a time-limit cut bootstraps while a
//! terminal state does not.

use crate::error::{CoreError, CoreResult};

/// A read-only view of a rollout for advantage estimation. All slices have length `num_steps × num_envs`.
#[derive(Debug, Clone, Copy)]
pub struct RolloutView<'a> {
    /// Rollout length per environment.
    pub num_steps: usize,
    /// Number of environments.
    pub num_envs: usize,
    /// Rewards.
    pub rewards: &'a [f32],
    /// V(s_t).
    pub values: &'a [f32],
    /// V(s_{t+1}), of the true next observation.
    pub next_values: &'a [f32],
    /// Terminal-state flags.
    pub terminated: &'a [bool],
    /// Time-limit flags.
    pub truncated: &'a [bool],
    /// Further named per-transition signals an estimator may use (for example `lyapunov`, `lyapunov_next`,
    /// `intrinsic`); same length and layout as `rewards`.
    pub extras: &'a [(&'a str, &'a [f32])],
}

impl<'a> RolloutView<'a> {
    /// The extra signal called `name`, if the producer supplied it.
    pub fn extra(&self, name: &str) -> Option<&'a [f32]> {
        self.extras
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }

    fn check(&self) -> CoreResult<()> {
        let n = self.num_steps * self.num_envs;
        let lens = [
            self.rewards.len(),
            self.values.len(),
            self.next_values.len(),
        ];
        let flags = [self.terminated.len(), self.truncated.len()];
        if lens.iter().chain(&flags).any(|&l| l != n)
            || self.extras.iter().any(|(_, v)| v.len() != n)
        {
            return Err(CoreError::Shape(format!(
                "rollout view of {} × {} has arrays of lengths {lens:?} / {flags:?}",
                self.num_steps, self.num_envs
            )));
        }
        Ok(())
    }
}

/// Advantages and the value targets (returns) that go with them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Advantages {
    /// A_t.
    pub advantages: Vec<f32>,
    /// Value-function targets, usually A_t + V(s_t).
    pub returns: Vec<f32>,
}

/// Turns a rollout into advantages. Implementations must be pure functions of the view.
pub trait AdvantageEstimator: Send + Sync {
    /// The name it is registered under.
    fn name(&self) -> &str;
    /// Computes advantages and returns.
    fn estimate(&self, view: &RolloutView<'_>) -> CoreResult<Advantages>;
}

/// Generalised advantage estimation (Schulman et al. 2016).
///
/// δ_t = r_t + γ (1 − terminated_t) V(s_{t+1}) − V(s_t);  A_t = δ_t + γ λ (1 − done_t) A_{t+1}, where
/// done = terminated ∨ truncated (the recursion never crosses an episode boundary) and V(s_{t+1}) is the value of the
/// true next observation. Returns are A_t + V(s_t).
pub fn gae(view: &RolloutView<'_>, gamma: f32, gae_lambda: f32) -> CoreResult<Advantages> {
    view.check()?;
    let (t_len, n) = (view.num_steps, view.num_envs);
    let mut adv = vec![0.0f32; t_len * n];
    for e in 0..n {
        let mut next_adv = 0.0f32;
        for t in (0..t_len).rev() {
            let i = t * n + e;
            let term = view.terminated[i];
            let done = term || view.truncated[i];
            let bootstrap = if term {
                0.0
            } else {
                gamma * view.next_values[i]
            };
            let delta = view.rewards[i] + bootstrap - view.values[i];
            let carry = if done {
                0.0
            } else {
                gamma * gae_lambda * next_adv
            };
            next_adv = delta + carry;
            adv[i] = next_adv;
        }
    }
    let returns = adv.iter().zip(view.values).map(|(a, v)| a + v).collect();
    Ok(Advantages {
        advantages: adv,
        returns,
    })
}

/// Parameters an estimator may be built from (taken from the algorithm's config).
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorParams {
    /// Discount factor γ.
    pub gamma: f32,
    /// GAE's λ.
    pub gae_lambda: f32,
    /// Further named coefficients the agent supplies (LTC: `beta1`, `beta2`, `beta3`, `lyapunov_alpha`,
    /// `lyapunov_k`, `control_dt`, `intrinsic_k`; PPO: none).
    pub coefficients: Vec<(String, f32)>,
}

impl EstimatorParams {
    /// The coefficient called `name`; an error naming it when the agent did not supply it (an estimator that
    /// needs LTC's coefficients, selected for an agent that has none).
    pub fn coefficient(&self, name: &str) -> CoreResult<f32> {
        self.coefficients
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
            .ok_or_else(|| {
                let have: Vec<&str> = self.coefficients.iter().map(|(n, _)| n.as_str()).collect();
                CoreError::Agent(format!(
                    "the estimator needs coefficient `{name}`, which this agent does not supply (it supplies: [{}]); \
                     estimators built on LTC's signals need algo.name = \"ltc\"",
                    have.join(", ")
                ))
            })
    }
}

/// GAE as an [`AdvantageEstimator`].
#[derive(Debug, Clone, PartialEq)]
pub struct Gae {
    /// Discount factor γ.
    pub gamma: f32,
    /// λ.
    pub gae_lambda: f32,
}

impl AdvantageEstimator for Gae {
    fn name(&self) -> &str {
        "gae"
    }
    fn estimate(&self, view: &RolloutView<'_>) -> CoreResult<Advantages> {
        gae(view, self.gamma, self.gae_lambda)
    }
}

/// A registry entry: a name, a one-line description and a constructor.
#[derive(Clone, Copy)]
pub struct EstimatorEntry {
    /// Name used in configs.
    pub name: &'static str,
    /// One line for `ltc-bench list`.
    pub description: &'static str,
    /// Builds the estimator; an error when `params` lack what it needs.
    pub build: fn(&EstimatorParams) -> CoreResult<Box<dyn AdvantageEstimator>>,
}

fn build_gae(p: &EstimatorParams) -> CoreResult<Box<dyn AdvantageEstimator>> {
    Ok(Box::new(Gae {
        gamma: p.gamma,
        gae_lambda: p.gae_lambda,
    }))
}

/// The built-in estimators. Crates with more estimators (LTC's hybrid one lives in `ltc-algos`) pass their own
/// entries to [`build_estimator`] alongside these.
pub fn registered_estimators() -> Vec<EstimatorEntry> {
    vec![EstimatorEntry {
        name: "gae",
        description: "GAE(γ, λ), Schulman et al. 2016",
        build: build_gae,
    }]
}

/// Names of `entries`, comma separated (for error messages).
pub fn estimator_names(entries: &[EstimatorEntry]) -> String {
    entries
        .iter()
        .map(|e| e.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Builds the estimator called `name` from `entries`.
pub fn build_estimator(
    entries: &[EstimatorEntry],
    name: &str,
    params: &EstimatorParams,
) -> CoreResult<Box<dyn AdvantageEstimator>> {
    let entry = entries
        .iter()
        .find(|e| e.name == name)
        .ok_or_else(|| CoreError::UnknownName {
            kind: "advantage estimator",
            name: name.to_owned(),
            allowed: estimator_names(entries),
        })?;
    (entry.build)(params)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view<'a>(
        r: &'a [f32],
        v: &'a [f32],
        nv: &'a [f32],
        te: &'a [bool],
        tr: &'a [bool],
    ) -> RolloutView<'a> {
        RolloutView {
            num_steps: r.len(),
            num_envs: 1,
            rewards: r,
            values: v,
            next_values: nv,
            terminated: te,
            truncated: tr,
            extras: &[],
        }
    }

    #[test]
    fn lambda_one_zero_values_gives_discounted_returns() {
        let r = [1.0, 2.0, 3.0];
        let z = [0.0; 3];
        let f = [false; 3];
        let a = gae(&view(&r, &z, &z, &f, &f), 0.5, 1.0).expect("gae");
        // A_2 = 3, A_1 = 2 + 0.5*3 = 3.5, A_0 = 1 + 0.5*3.5 = 2.75
        assert_eq!(a.advantages, vec![2.75, 3.5, 3.0]);
        assert_eq!(a.returns, a.advantages);
    }

    #[test]
    fn lambda_zero_is_one_step_td_error() {
        let r = [1.0, 1.0];
        let v = [0.5, 0.25];
        let nv = [0.25, 2.0];
        let f = [false; 2];
        let a = gae(&view(&r, &v, &nv, &f, &f), 0.9, 0.0).expect("gae");
        assert!((a.advantages[0] - (1.0 + 0.9 * 0.25 - 0.5)).abs() < 1e-6);
        assert!((a.advantages[1] - (1.0 + 0.9 * 2.0 - 0.25)).abs() < 1e-6);
    }

    #[test]
    fn termination_does_not_bootstrap_but_truncation_does() {
        let r = [0.0, 1.0, 0.0];
        let v = [0.0, 0.0, 0.0];
        let nv = [0.0, 10.0, 0.0];
        let no = [false; 3];
        let hit = [false, true, false];
        let term = gae(&view(&r, &v, &nv, &hit, &no), 0.9, 0.95).expect("gae");
        let trunc = gae(&view(&r, &v, &nv, &no, &hit), 0.9, 0.95).expect("gae");
        assert!((term.advantages[1] - 1.0).abs() < 1e-6);
        assert!((trunc.advantages[1] - (1.0 + 0.9 * 10.0)).abs() < 1e-6);
        // Neither recursion crosses the boundary into step 2 ...
        assert!((term.advantages[0] - 0.9 * 0.95 * 1.0).abs() < 1e-6);
        assert!((trunc.advantages[0] - 0.9 * 0.95 * 10.0).abs() < 1e-5);
    }

    #[test]
    fn envs_are_independent_in_time_major_layout() {
        // two envs, two steps; env 1 terminates at t = 0
        let r = [1.0, 5.0, 1.0, 5.0];
        let z = [0.0; 4];
        let te = [false, true, false, false];
        let f = [false; 4];
        let v = RolloutView {
            num_steps: 2,
            num_envs: 2,
            ..view(&r, &z, &z, &te, &f)
        };
        let a = gae(&v, 1.0, 1.0).expect("gae");
        assert_eq!(a.advantages, vec![2.0, 5.0, 1.0, 5.0]);
    }

    #[test]
    fn registry_builds_by_name_and_lists_allowed_on_error() {
        let p = EstimatorParams {
            gamma: 0.99,
            gae_lambda: 0.95,
            coefficients: vec![],
        };
        let reg = registered_estimators();
        assert_eq!(build_estimator(&reg, "gae", &p).expect("gae").name(), "gae");
        let Err(err) = build_estimator(&reg, "gea", &p) else {
            panic!("`gea` should be rejected")
        };
        let msg = err.to_string();
        assert!(
            msg.contains("gea") && msg.contains("allowed values: gae"),
            "{msg}"
        );
    }

    #[test]
    fn mismatched_lengths_are_an_error() {
        let r = [1.0, 2.0];
        let z = [0.0; 1];
        let f = [false; 2];
        assert!(gae(&view(&r, &z, &z, &f, &f), 0.9, 0.9).is_err());
    }
}
