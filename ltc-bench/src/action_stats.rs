//! `ltc-bench eval --action-stats`: where a policy's actions sit against the env's action bounds, per action group.
//!
//! The env clips every action to its bounds, so an action mean far outside them makes the exploration noise
//! around it invisible to the env: the return no longer depends on the noise, and the policy gradient of that
//! mean and its σ vanishes. This tallies, over every control step of an evaluation, the policy's actions as it
//! returns them (before the env's clip) per group of the action layout: their mean, mean magnitude and the
//! fraction outside the bounds.

use std::ops::Range;
use std::path::Path;

use ltc_core::{ActMode, Agent, CoreResult, EnvSpec, Transition, UpdateStats};
use serde::Serialize;

/// One action group's tally.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupStats {
    /// The group's name (the catch tasks: `ltc_envs::catch::action_layout`, e.g. `hand1.base_force`).
    pub group: String,
    /// Its action indices, `[start, end)`.
    pub range: [usize; 2],
    /// Mean action value.
    pub mean: f64,
    /// Mean absolute action value.
    pub mean_abs: f64,
    /// Fraction of the group's action values outside the env's bounds (which the env clips).
    pub outside_bounds: f64,
    /// Mean action value of each index of the group.
    pub index_mean: Vec<f64>,
    /// Fraction outside the bounds of each index of the group.
    pub index_outside: Vec<f64>,
}

/// The action groups of `spec`: the catch tasks' layout (hand 0 is the thrower), one group `action` otherwise.
pub fn groups(spec: &EnvSpec) -> Vec<(String, Range<usize>)> {
    let catch = ltc_envs::catch::action_layout();
    let covers = catch.last().is_some_and(|g| g.1.end == spec.act_dim);
    if ltc_envs::catch::Task::from_id(&spec.id).is_some() && covers {
        catch.into_iter().map(|(n, r, _)| (n, r)).collect()
    } else {
        vec![("action".to_owned(), 0..spec.act_dim)]
    }
}

/// An agent that passes every call to `inner` and tallies the actions `act` returns.
pub struct ActionTally<'a> {
    inner: &'a mut dyn Agent,
    low: Vec<f32>,
    high: Vec<f32>,
    sum: Vec<f64>,
    sum_abs: Vec<f64>,
    outside: Vec<u64>,
    rows: u64,
}

impl<'a> ActionTally<'a> {
    /// Tallies `inner`'s actions against `spec`'s bounds.
    pub fn new(inner: &'a mut dyn Agent, spec: &EnvSpec) -> Self {
        let d = spec.act_dim;
        Self {
            inner,
            low: spec.act_low.clone(),
            high: spec.act_high.clone(),
            sum: vec![0.0; d],
            sum_abs: vec![0.0; d],
            outside: vec![0; d],
            rows: 0,
        }
    }

    fn add(&mut self, actions: &[f32]) {
        let d = self.low.len();
        for row in actions.chunks_exact(d) {
            for (i, &a) in row.iter().enumerate() {
                self.sum[i] += f64::from(a);
                self.sum_abs[i] += f64::from(a.abs());
                self.outside[i] += u64::from(a < self.low[i] || a > self.high[i]);
            }
            self.rows += 1;
        }
    }

    /// The tally per group (NaN means where nothing was tallied).
    pub fn stats(&self, groups: &[(String, Range<usize>)]) -> Vec<GroupStats> {
        groups
            .iter()
            .map(|(name, r)| {
                let n = (self.rows * r.len() as u64) as f64;
                let total = |v: &[f64]| v[r.clone()].iter().sum::<f64>() / n;
                let out: u64 = self.outside[r.clone()].iter().sum();
                let rows = self.rows as f64;
                GroupStats {
                    group: name.clone(),
                    range: [r.start, r.end],
                    mean: total(&self.sum),
                    mean_abs: total(&self.sum_abs),
                    outside_bounds: out as f64 / n,
                    index_mean: self.sum[r.clone()].iter().map(|v| v / rows).collect(),
                    index_outside: self.outside[r.clone()]
                        .iter()
                        .map(|&v| v as f64 / rows)
                        .collect(),
                }
            })
            .collect()
    }
}

impl Agent for ActionTally<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn act(&mut self, obs: &[f32], mode: ActMode) -> CoreResult<Vec<f32>> {
        let a = self.inner.act(obs, mode)?;
        self.add(&a);
        Ok(a)
    }
    fn observe(&mut self, t: &Transition<'_>) -> CoreResult<()> {
        self.inner.observe(t)
    }
    fn ready(&self) -> bool {
        self.inner.ready()
    }
    fn update(&mut self) -> CoreResult<UpdateStats> {
        self.inner.update()
    }
    fn save(&self, dir: &Path) -> CoreResult<()> {
        self.inner.save(dir)
    }
    fn load(&mut self, dir: &Path) -> CoreResult<()> {
        self.inner.load(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Fixed(Vec<f32>);
    impl Agent for Fixed {
        fn name(&self) -> &str {
            "fixed"
        }
        fn act(&mut self, _: &[f32], _: ActMode) -> CoreResult<Vec<f32>> {
            Ok(self.0.clone())
        }
        fn observe(&mut self, _: &Transition<'_>) -> CoreResult<()> {
            Ok(())
        }
        fn ready(&self) -> bool {
            false
        }
        fn update(&mut self) -> CoreResult<UpdateStats> {
            Ok(Vec::new())
        }
        fn save(&self, _: &Path) -> CoreResult<()> {
            Ok(())
        }
        fn load(&mut self, _: &Path) -> CoreResult<()> {
            Ok(())
        }
    }

    fn spec(act_dim: usize) -> EnvSpec {
        EnvSpec::symmetric("toy", 1, 1.0, act_dim, 1.0, 10, 0.1)
    }

    #[test]
    fn tallies_mean_magnitude_and_the_fraction_outside_the_bounds() {
        // Two rows of three actions: group a = index 0, group b = indices 1..3.
        let mut inner = Fixed(vec![0.5, 2.0, -0.5, -1.5, 1.0, -3.0]);
        let s = spec(3);
        let mut t = ActionTally::new(&mut inner, &s);
        t.act(&[0.0, 0.0], ActMode::Deterministic).expect("act");
        let g = t.stats(&[("a".into(), 0..1), ("b".into(), 1..3)]);
        assert_eq!(g[0].mean, -0.5);
        assert_eq!(g[0].mean_abs, 1.0);
        assert_eq!(g[0].outside_bounds, 0.5);
        // b: 2.0, -0.5, 1.0 (on the bound: inside), -3.0.
        assert_eq!(g[1].mean, -0.125);
        assert_eq!(g[1].mean_abs, 1.625);
        assert_eq!(g[1].outside_bounds, 0.5);
        assert_eq!(g[1].range, [1, 3]);
        assert_eq!(g[1].index_mean, vec![1.5, -1.75]);
        assert_eq!(g[1].index_outside, vec![0.5, 0.5]);
    }

    #[test]
    fn the_catch_tasks_group_by_hand_and_other_envs_have_one_group() {
        let mut s = spec(52);
        s.id = "underarm".into();
        let g = groups(&s);
        assert_eq!(g.len(), 6);
        assert_eq!(g[3].0, "hand1.base_force");
        assert_eq!(g[5].1, 32..52);
        s.id = "pendulum".into();
        assert_eq!(groups(&s), vec![("action".to_owned(), 0..52)]);
    }
}
