//! The replay buffer of the off-policy agents (SAC, DDPG): a ring of transitions `(s, a, r, s', terminated)`,
//! sized in transitions, with seeded uniform sampling.
//!
//! `s'` is the true next observation (the final observation where an episode was truncated), and only
//! `terminated` is kept: a truncated transition bootstraps from `s'` like any other, a terminated one does not.
//! Its memory is known from its sizes before anything is allocated ([`replay_bytes`]), so a config that does not
//! fit the machine is rejected up front ([`check_replay_fits`]).

use rand::RngExt;

use crate::config::ConfigError;
use crate::error::{CoreError, CoreResult};
use crate::seed::SeedStream;

/// Bytes a buffer of `capacity` transitions of these widths holds: two observations, an action, a reward and a
/// flag per transition.
pub fn replay_bytes(capacity: usize, obs_dim: usize, act_dim: usize) -> u64 {
    let floats = 2 * obs_dim as u64 + act_dim as u64 + 1;
    capacity as u64 * (floats * 4 + 1)
}

/// The memory available to new allocations, from `/proc/meminfo`'s `MemAvailable` (Linux); `None` elsewhere.
pub fn available_memory_bytes() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Rejects a buffer that would take more than `available` bytes (pass [`available_memory_bytes`]; `None` skips the
/// check where the platform does not say). The error names `key` (for example `algo.sac.buffer_size`), the bytes
/// needed and the bytes available.
pub fn check_replay_fits(
    key: &str,
    capacity: usize,
    obs_dim: usize,
    act_dim: usize,
    available: Option<u64>,
) -> Result<(), ConfigError> {
    let need = replay_bytes(capacity, obs_dim, act_dim);
    match available {
        Some(avail) if need > avail => Err(ConfigError::new(
            key,
            format!(
                "{capacity} transitions of {obs_dim} observations and {act_dim} actions need {:.1} GB, but {:.1} GB \
                 of memory are available; allowed: at most {} transitions here",
                need as f64 / 1e9,
                avail as f64 / 1e9,
                avail / replay_bytes(1, obs_dim, act_dim).max(1)
            ),
        )),
        _ => Ok(()),
    }
}

/// A batch drawn from a [`ReplayBuffer`], row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplaySample {
    /// `batch × obs_dim`.
    pub obs: Vec<f32>,
    /// `batch × act_dim`.
    pub actions: Vec<f32>,
    /// `batch`.
    pub rewards: Vec<f32>,
    /// `batch × obs_dim`, the true next observations.
    pub next_obs: Vec<f32>,
    /// `batch`: 1.0 where the transition terminated, else 0.0.
    pub terminated: Vec<f32>,
}

/// A ring buffer of transitions; the oldest are overwritten once it is full.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    capacity: usize,
    obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    terminated: Vec<bool>,
    /// Next slot to write.
    pos: usize,
    /// Transitions held (≤ capacity).
    len: usize,
}

impl ReplayBuffer {
    /// An empty buffer for `capacity` transitions (allocated up front).
    pub fn new(capacity: usize, obs_dim: usize, act_dim: usize) -> CoreResult<Self> {
        if capacity == 0 || obs_dim == 0 || act_dim == 0 {
            return Err(CoreError::Shape(format!(
                "a replay buffer needs a positive capacity and widths, got {capacity} × ({obs_dim}, {act_dim})"
            )));
        }
        Ok(Self {
            capacity,
            obs_dim,
            act_dim,
            obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * act_dim],
            rewards: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            terminated: vec![false; capacity],
            pos: 0,
            len: 0,
        })
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Maximum transitions held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Appends one transition per environment: `obs`/`next_obs` are `n × obs_dim`, `actions` `n × act_dim`,
    /// `rewards` and `terminated` `n`.
    pub fn push(
        &mut self,
        obs: &[f32],
        actions: &[f32],
        rewards: &[f32],
        next_obs: &[f32],
        terminated: &[bool],
    ) -> CoreResult<()> {
        let n = rewards.len();
        let (d, a) = (self.obs_dim, self.act_dim);
        if obs.len() != n * d
            || next_obs.len() != n * d
            || actions.len() != n * a
            || terminated.len() != n
        {
            return Err(CoreError::Shape(format!(
                "replay push of {n} transitions: obs {}, actions {}, next_obs {}, terminated {} (widths {d}, {a})",
                obs.len(),
                actions.len(),
                next_obs.len(),
                terminated.len()
            )));
        }
        for i in 0..n {
            let p = self.pos;
            self.obs[p * d..(p + 1) * d].copy_from_slice(&obs[i * d..(i + 1) * d]);
            self.next_obs[p * d..(p + 1) * d].copy_from_slice(&next_obs[i * d..(i + 1) * d]);
            self.actions[p * a..(p + 1) * a].copy_from_slice(&actions[i * a..(i + 1) * a]);
            self.rewards[p] = rewards[i];
            self.terminated[p] = terminated[i];
            self.pos = (p + 1) % self.capacity;
            self.len = (self.len + 1).min(self.capacity);
        }
        Ok(())
    }

    /// `batch` transitions drawn uniformly with replacement from those held, with `rng` (the caller's seeded
    /// stream). An empty buffer is an error.
    pub fn sample(&self, batch: usize, rng: &mut SeedStream) -> CoreResult<ReplaySample> {
        if self.len == 0 {
            return Err(CoreError::Agent(
                "cannot sample from an empty replay buffer".into(),
            ));
        }
        let (d, a) = (self.obs_dim, self.act_dim);
        let mut s = ReplaySample {
            obs: Vec::with_capacity(batch * d),
            actions: Vec::with_capacity(batch * a),
            rewards: Vec::with_capacity(batch),
            next_obs: Vec::with_capacity(batch * d),
            terminated: Vec::with_capacity(batch),
        };
        for _ in 0..batch {
            let i = rng.random_range(0..self.len);
            s.obs.extend_from_slice(&self.obs[i * d..(i + 1) * d]);
            s.next_obs
                .extend_from_slice(&self.next_obs[i * d..(i + 1) * d]);
            s.actions
                .extend_from_slice(&self.actions[i * a..(i + 1) * a]);
            s.rewards.push(self.rewards[i]);
            s.terminated
                .push(if self.terminated[i] { 1.0 } else { 0.0 });
        }
        Ok(s)
    }

    /// The stored arrays in slot order and the ring state `(pos, len)`, for checkpoints.
    pub fn parts(&self) -> ReplayParts<'_> {
        ReplayParts {
            obs: &self.obs,
            actions: &self.actions,
            rewards: &self.rewards,
            next_obs: &self.next_obs,
            terminated: &self.terminated,
            pos: self.pos,
            len: self.len,
        }
    }

    /// Restores what [`Self::parts`] returned (of a buffer with the same sizes).
    pub fn restore(&mut self, parts: ReplayParts<'_>) -> CoreResult<()> {
        let same = parts.obs.len() == self.obs.len()
            && parts.actions.len() == self.actions.len()
            && parts.rewards.len() == self.rewards.len()
            && parts.next_obs.len() == self.next_obs.len()
            && parts.terminated.len() == self.terminated.len()
            && parts.pos < self.capacity
            && parts.len <= self.capacity;
        if !same {
            return Err(CoreError::Shape(
                "replay buffer state of another size".into(),
            ));
        }
        self.obs.copy_from_slice(parts.obs);
        self.actions.copy_from_slice(parts.actions);
        self.rewards.copy_from_slice(parts.rewards);
        self.next_obs.copy_from_slice(parts.next_obs);
        self.terminated.copy_from_slice(parts.terminated);
        (self.pos, self.len) = (parts.pos, parts.len);
        Ok(())
    }
}

/// A [`ReplayBuffer`]'s contents, borrowed (see [`ReplayBuffer::parts`]).
#[derive(Debug, Clone, Copy)]
pub struct ReplayParts<'a> {
    /// `capacity × obs_dim`.
    pub obs: &'a [f32],
    /// `capacity × act_dim`.
    pub actions: &'a [f32],
    /// `capacity`.
    pub rewards: &'a [f32],
    /// `capacity × obs_dim`.
    pub next_obs: &'a [f32],
    /// `capacity`.
    pub terminated: &'a [bool],
    /// Next slot to write.
    pub pos: usize,
    /// Transitions held.
    pub len: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed::rng_for;

    fn push_one(b: &mut ReplayBuffer, x: f32) {
        b.push(&[x], &[-x], &[x * 10.0], &[x + 0.5], &[x > 2.5])
            .expect("push");
    }

    #[test]
    fn wraps_around_overwriting_the_oldest() {
        let mut b = ReplayBuffer::new(3, 1, 1).expect("new");
        for x in 0..5 {
            push_one(&mut b, x as f32);
        }
        assert_eq!(b.len(), 3);
        // slots: 3, 4, 2 (0 and 1 overwritten)
        assert_eq!(b.parts().obs, &[3.0, 4.0, 2.0]);
        assert_eq!(b.parts().pos, 2);
        let s = b.sample(200, &mut rng_for(0, "replay", 0)).expect("sample");
        assert!(s.obs.iter().all(|&x| (2.0..=4.0).contains(&x)));
        for i in 0..200 {
            let x = s.obs[i];
            assert_eq!(
                (s.actions[i], s.rewards[i], s.next_obs[i]),
                (-x, x * 10.0, x + 0.5)
            );
            assert_eq!(s.terminated[i], if x > 2.5 { 1.0 } else { 0.0 });
        }
        for want in [2.0, 3.0, 4.0] {
            assert!(s.obs.contains(&want), "{want} never sampled");
        }
    }

    #[test]
    fn sampling_is_seeded() {
        let mut b = ReplayBuffer::new(50, 1, 1).expect("new");
        for x in 0..50 {
            push_one(&mut b, x as f32);
        }
        let a = b.sample(32, &mut rng_for(3, "replay", 0)).expect("a");
        let same = b.sample(32, &mut rng_for(3, "replay", 0)).expect("same");
        let other = b.sample(32, &mut rng_for(4, "replay", 0)).expect("other");
        assert_eq!(a, same);
        assert_ne!(a, other);
    }

    #[test]
    fn bad_shapes_and_empty_sampling_are_errors() {
        let mut b = ReplayBuffer::new(4, 2, 1).expect("new");
        assert!(
            b.push(&[0.0], &[0.0], &[0.0], &[0.0, 0.0], &[false])
                .is_err()
        );
        assert!(b.sample(1, &mut rng_for(0, "r", 0)).is_err());
        assert!(ReplayBuffer::new(0, 2, 1).is_err());
    }

    #[test]
    fn memory_is_checked_before_allocation_with_the_key_named() {
        // the paper's SAC: 2,304 envs × 5,000 steps of 424 observations and 52 actions (~41.5 GB)
        let need = replay_bytes(2_304 * 5_000, 424, 52);
        assert_eq!(need, 11_520_000 * (901 * 4 + 1), "{need}");
        let e = check_replay_fits(
            "algo.sac.buffer_size",
            2_304 * 5_000,
            424,
            52,
            Some(24_000_000_000),
        )
        .expect_err("too big");
        let msg = e.to_string();
        assert!(
            msg.contains("algo.sac.buffer_size") && msg.contains("41.5 GB"),
            "{msg}"
        );
        assert!(check_replay_fits("k", 1_000_000, 3, 1, Some(24_000_000_000)).is_ok());
    }

    #[test]
    fn restore_round_trip() {
        let mut a = ReplayBuffer::new(3, 1, 1).expect("new");
        for x in 0..4 {
            push_one(&mut a, x as f32);
        }
        let mut b = ReplayBuffer::new(3, 1, 1).expect("new");
        b.restore(a.parts()).expect("restore");
        assert_eq!(a, b);
        let mut small = ReplayBuffer::new(2, 1, 1).expect("new");
        assert!(small.restore(a.parts()).is_err());
    }
}
