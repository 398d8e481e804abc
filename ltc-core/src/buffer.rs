//! The on-policy rollout buffer and shuffled minibatches.
//!
//! Storage is time-major (`t * num_envs + e`), matching [`crate::RolloutView`].

use rand::seq::SliceRandom;

use crate::advantage::RolloutView;
use crate::error::{CoreError, CoreResult};
use crate::seed::SeedStream;

/// A fixed-size rollout of `num_steps` steps of `num_envs` environments.
#[derive(Debug, Clone)]
pub struct RolloutBuffer {
    /// Steps per environment per rollout.
    pub num_steps: usize,
    /// Number of environments.
    pub num_envs: usize,
    /// Observation dimension.
    pub obs_dim: usize,
    /// Action dimension.
    pub act_dim: usize,
    /// Observations (`len × obs_dim`).
    pub obs: Vec<f32>,
    /// Actions as sampled (`len × act_dim`).
    pub actions: Vec<f32>,
    /// Log-probabilities of the actions under the behaviour policy.
    pub log_probs: Vec<f32>,
    /// V(s_t).
    pub values: Vec<f32>,
    /// V(s_{t+1}) of the true next observation; filled as the rollout goes (see [`RolloutBuffer::push`]).
    pub next_values: Vec<f32>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// Terminal-state flags.
    pub terminated: Vec<bool>,
    /// Time-limit flags.
    pub truncated: Vec<bool>,
}

/// One vectorised step to store (row-major over environments).
#[derive(Debug, Clone, Copy)]
pub struct StepRows<'a> {
    /// Observations.
    pub obs: &'a [f32],
    /// Actions.
    pub actions: &'a [f32],
    /// Log-probabilities.
    pub log_probs: &'a [f32],
    /// Values of `obs`.
    pub values: &'a [f32],
    /// Rewards.
    pub rewards: &'a [f32],
    /// Terminal flags.
    pub terminated: &'a [bool],
    /// Truncation flags.
    pub truncated: &'a [bool],
}

impl RolloutBuffer {
    /// An empty buffer.
    pub fn new(num_steps: usize, num_envs: usize, obs_dim: usize, act_dim: usize) -> Self {
        let cap = num_steps * num_envs;
        Self {
            num_steps,
            num_envs,
            obs_dim,
            act_dim,
            obs: Vec::with_capacity(cap * obs_dim),
            actions: Vec::with_capacity(cap * act_dim),
            log_probs: Vec::with_capacity(cap),
            values: Vec::with_capacity(cap),
            next_values: Vec::with_capacity(cap),
            rewards: Vec::with_capacity(cap),
            terminated: Vec::with_capacity(cap),
            truncated: Vec::with_capacity(cap),
        }
    }

    /// Number of stored transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Whether `num_steps` steps are stored.
    pub fn is_full(&self) -> bool {
        self.len() >= self.num_steps * self.num_envs
    }

    /// Steps stored so far.
    pub fn steps(&self) -> usize {
        self.len() / self.num_envs.max(1)
    }

    /// Appends one vectorised step. `next_values` of the *previous* step are completed from this step's values for
    /// environments that did not end; [`RolloutBuffer::set_next_values`] fills those that did, and the last step.
    pub fn push(&mut self, rows: StepRows<'_>) -> CoreResult<()> {
        let n = self.num_envs;
        if self.is_full() {
            return Err(CoreError::Shape("rollout buffer is full".into()));
        }
        if rows.obs.len() != n * self.obs_dim
            || rows.actions.len() != n * self.act_dim
            || rows.rewards.len() != n
        {
            return Err(CoreError::Shape(format!(
                "step rows have obs {}, actions {}, rewards {} for {n} envs",
                rows.obs.len(),
                rows.actions.len(),
                rows.rewards.len()
            )));
        }
        if !self.is_empty() {
            let start = self.len() - n;
            for e in 0..n {
                let i = start + e;
                if !(self.terminated[i] || self.truncated[i]) {
                    self.next_values[i] = rows.values[e];
                }
            }
        }
        self.obs.extend_from_slice(rows.obs);
        self.actions.extend_from_slice(rows.actions);
        self.log_probs.extend_from_slice(rows.log_probs);
        self.values.extend_from_slice(rows.values);
        self.rewards.extend_from_slice(rows.rewards);
        self.terminated.extend_from_slice(rows.terminated);
        self.truncated.extend_from_slice(rows.truncated);
        self.next_values.extend(std::iter::repeat_n(0.0, n));
        Ok(())
    }

    /// Sets V(s_{t+1}) of environment `env` at the latest stored step (for an episode that ended there, or for the
    /// bootstrap value at the end of the rollout).
    pub fn set_next_value(&mut self, env: usize, value: f32) {
        if let Some(start) = self.len().checked_sub(self.num_envs) {
            self.next_values[start + env] = value;
        }
    }

    /// A view for advantage estimation.
    pub fn view<'a>(&'a self, extras: &'a [(&'a str, &'a [f32])]) -> RolloutView<'a> {
        RolloutView {
            num_steps: self.steps(),
            num_envs: self.num_envs,
            rewards: &self.rewards,
            values: &self.values,
            next_values: &self.next_values,
            terminated: &self.terminated,
            truncated: &self.truncated,
            extras,
        }
    }

    /// Empties the buffer, keeping its allocations.
    pub fn clear(&mut self) {
        self.obs.clear();
        self.actions.clear();
        self.log_probs.clear();
        self.values.clear();
        self.next_values.clear();
        self.rewards.clear();
        self.terminated.clear();
        self.truncated.clear();
    }
}

/// Shuffles `0..len` with `rng` and splits it into `num_minibatches` batches of equal size (the remainder of
/// `len / num_minibatches` is dropped, as in SB3 and rsl_rl).
pub fn minibatch_indices(
    len: usize,
    num_minibatches: usize,
    rng: &mut SeedStream,
) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..len).collect();
    idx.shuffle(rng);
    let k = num_minibatches.max(1);
    let size = (len / k).max(1);
    idx.chunks(size).take(k).map(<[usize]>::to_vec).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed::rng_for;

    fn push(buf: &mut RolloutBuffer, v: [f32; 2], term: [bool; 2], trunc: [bool; 2]) {
        let rows = StepRows {
            obs: &[0.0; 2],
            actions: &[0.0; 2],
            log_probs: &[0.0; 2],
            values: &v,
            rewards: &[1.0; 2],
            terminated: &term,
            truncated: &trunc,
        };
        buf.push(rows).expect("push");
    }

    #[test]
    fn next_values_follow_unless_episode_ended() {
        let mut b = RolloutBuffer::new(2, 2, 1, 1);
        push(&mut b, [1.0, 2.0], [false, true], [false, false]);
        push(&mut b, [3.0, 4.0], [false, false], [false, false]);
        b.set_next_value(0, 7.0);
        b.set_next_value(1, 8.0);
        assert_eq!(b.next_values, vec![3.0, 0.0, 7.0, 8.0]);
        assert!(b.is_full());
        assert!(
            b.push(StepRows {
                obs: &[],
                actions: &[],
                log_probs: &[],
                values: &[],
                rewards: &[],
                terminated: &[],
                truncated: &[]
            })
            .is_err()
        );
    }

    #[test]
    fn minibatches_partition_a_permutation() {
        let mut rng = rng_for(0, "shuffle", 0);
        let mb = minibatch_indices(12, 4, &mut rng);
        assert_eq!(mb.len(), 4);
        let mut all: Vec<usize> = mb.concat();
        assert_ne!(
            all,
            (0..12).collect::<Vec<_>>(),
            "indices should be shuffled"
        );
        all.sort_unstable();
        assert_eq!(all, (0..12).collect::<Vec<_>>());
        let again = minibatch_indices(12, 4, &mut rng_for(0, "shuffle", 0));
        assert_eq!(mb, again);
    }
}
