//! N environments stepped together, with automatic reset.
//!
//! After a step, [`VecEnv::obs`] holds the observation each environment will act on next (the first observation of
//! a new episode where one ended), while [`VecStep::final_obs`] holds the true next observation of every
//! environment, so values bootstrap correctly on truncation.

use std::collections::VecDeque;
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

use crate::env::{Env, EnvError, EnvSpec, StepOutcome};
use crate::error::{CoreError, CoreResult};
use crate::seed::derive_seed;

/// A finished episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    /// Index of the environment that ran it.
    pub env_index: usize,
    /// Undiscounted return.
    pub episode_return: f64,
    /// Number of steps.
    pub length: usize,
    /// Success as the task defines it (the last step's flag), where it defines one.
    pub success: Option<bool>,
    /// Whether it ended by termination (`true`) or truncation (`false`).
    pub terminated: bool,
    /// The named scalars of the episode's final step ([`crate::StepInfo::scalars`]).
    pub scalars: Vec<(&'static str, f64)>,
    /// The environment's [`Env::variant`] (for the catch tasks, the object).
    pub variant: Option<String>,
}

impl EpisodeRecord {
    /// The final step's scalar `name`, if the environment reports it.
    pub fn scalar(&self, name: &str) -> Option<f64> {
        crate::env::find_scalar(&self.scalars, name)
    }
}

/// The result of stepping all environments once.
#[derive(Debug, Clone, Default)]
pub struct VecStep {
    /// Rewards, one per environment.
    pub rewards: Vec<f32>,
    /// Termination flags.
    pub terminated: Vec<bool>,
    /// Truncation flags.
    pub truncated: Vec<bool>,
    /// The true next observation of every environment (`num_envs × obs_dim`, row-major), before any reset.
    pub final_obs: Vec<f32>,
    /// Episodes that ended in this step.
    pub episodes: Vec<EpisodeRecord>,
}

/// One environment's work item of a step: its slot and outcome, its action row, its final-observation row and its
/// observation row.
type StepItem<'a> = (
    (&'a mut Slot, &'a mut StepOutcome),
    (&'a [f32], (&'a mut [f32], &'a mut [f32])),
);

struct Slot {
    env: Box<dyn Env>,
    ret: f64,
    len: usize,
    /// Steps since the vector's reset.
    steps: u64,
    /// The failure of its last step or automatic reset, reported by [`VecEnv::step`].
    error: Option<(&'static str, EnvError)>,
    /// Nanoseconds its last step (and reset, if it finished) took; a parallel step runs each thread's own envs
    /// dearest first.
    cost_ns: u64,
}

/// A vector of environments with identical specs.
pub struct VecEnv {
    slots: Vec<Slot>,
    spec: EnvSpec,
    obs: Vec<f32>,
    parallel: bool,
    last: VecStep,
    outcomes: Vec<StepOutcome>,
}

/// Runs `work` on every item on rayon's current pool, each env on the same thread step after step where the load
/// allows. Env `i` of `n` belongs to thread `i · T / n`; each thread runs its own envs, dearest first, then takes the
/// cheapest remaining ones of the others. Keeping an env on one thread keeps its world in that core's cache and its
/// buffers in that thread's allocator heap (an env that moves frees on one thread what it allocated on another);
/// taking from the others keeps the threads balanced when step costs differ (objects, contacts, resets). Which thread
/// runs an env never changes its result.
fn run_with_affinity<T: Send>(items: Vec<T>, cost: impl Fn(&T) -> u64, work: impl Fn(T) + Sync) {
    let n = items.len();
    let threads = rayon::current_num_threads().clamp(1, n.max(1));
    let mut homes: Vec<Vec<T>> = (0..threads).map(|_| Vec::new()).collect();
    for (i, item) in items.into_iter().enumerate() {
        homes[i * threads / n].push(item);
    }
    let queues: Vec<Mutex<VecDeque<T>>> = homes
        .into_iter()
        .map(|mut home| {
            home.sort_by_key(|item| std::cmp::Reverse(cost(item)));
            Mutex::new(home.into())
        })
        .collect();
    rayon::broadcast(|ctx| {
        let me = ctx.index() % threads;
        loop {
            let own = take(&queues[me], VecDeque::pop_front);
            let item = own.or_else(|| {
                (1..threads).find_map(|k| take(&queues[(me + k) % threads], VecDeque::pop_back))
            });
            match item {
                Some(item) => work(item),
                None => break,
            }
        }
    });
}

/// Takes one item out of a queue (a poisoned lock only means another worker panicked; the queue is intact).
fn take<T>(queue: &Mutex<VecDeque<T>>, pop: fn(&mut VecDeque<T>) -> Option<T>) -> Option<T> {
    pop(&mut queue.lock().unwrap_or_else(PoisonError::into_inner))
}

impl VecEnv {
    /// Wraps `envs` (at least one, all with the same dimensions). With `parallel`, steps run on rayon's current pool.
    pub fn new(envs: Vec<Box<dyn Env>>, parallel: bool) -> CoreResult<Self> {
        let first = envs
            .first()
            .ok_or_else(|| CoreError::Shape("VecEnv needs at least one environment".into()))?;
        let spec = first.spec().clone();
        for (i, e) in envs.iter().enumerate() {
            let s = e.spec();
            if s.obs_dim != spec.obs_dim || s.act_dim != spec.act_dim {
                return Err(CoreError::Shape(format!(
                    "environment {i} has dims ({}, {}) but environment 0 has ({}, {})",
                    s.obs_dim, s.act_dim, spec.obs_dim, spec.act_dim
                )));
            }
        }
        let n = envs.len();
        let slots = envs
            .into_iter()
            .map(|env| Slot {
                env,
                ret: 0.0,
                len: 0,
                steps: 0,
                error: None,
                cost_ns: 0,
            })
            .collect();
        Ok(Self {
            slots,
            obs: vec![0.0; n * spec.obs_dim],
            spec,
            parallel,
            last: VecStep::default(),
            outcomes: vec![StepOutcome::default(); n],
        })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// The shared spec (that of environment 0).
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The data of the latest [`VecEnv::step`].
    pub fn last_step(&self) -> &VecStep {
        &self.last
    }

    /// Current observations, `num_envs × obs_dim`, row-major.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// Resets every environment; environment `i` is seeded with `derive_seed(seed, "env", i)`. The first failing
    /// environment's error is returned as [`CoreError::Env`].
    pub fn reset(&mut self, seed: u64) -> CoreResult<&[f32]> {
        let d = self.spec.obs_dim;
        for (i, (slot, o)) in self
            .slots
            .iter_mut()
            .zip(self.obs.chunks_mut(d))
            .enumerate()
        {
            slot.ret = 0.0;
            slot.len = 0;
            slot.steps = 0;
            slot.error = None;
            if let Err(e) = slot.env.reset(Some(derive_seed(seed, "env", i as u64)), o) {
                return Err(env_error(i, slot, "reset", e));
            }
        }
        Ok(&self.obs)
    }

    /// Steps every environment with its row of `actions` (`num_envs × act_dim`), resets finished ones and returns
    /// the step's data. Environments continue their own random streams across resets. If an environment's step or
    /// automatic reset fails, the lowest-indexed failure is returned as [`CoreError::Env`] and the vector must be
    /// [`VecEnv::reset`] before it is stepped again.
    pub fn step(&mut self, actions: &[f32]) -> CoreResult<&VecStep> {
        let (n, d, a) = (self.slots.len(), self.spec.obs_dim, self.spec.act_dim);
        if actions.len() != n * a {
            return Err(CoreError::Shape(format!(
                "actions have length {}, expected {n} × {a}",
                actions.len()
            )));
        }
        let last = &mut self.last;
        last.final_obs.resize(n * d, 0.0);
        // Each env resets right after its own step, inside the (parallel) work item: envs are independent, so this
        // is the same as resetting them one after the other afterwards, without a serial tail.
        let work = |((slot, out), (act, (fin, obs))): StepItem<'_>| {
            let start = Instant::now();
            slot.steps += 1;
            match slot.env.step(act, fin) {
                Ok(o) => *out = o,
                Err(e) => slot.error = Some(("step", e)),
            }
            obs.copy_from_slice(fin);
            if slot.error.is_none()
                && (out.terminated || out.truncated)
                && let Err(e) = slot.env.reset(None, obs)
            {
                slot.error = Some(("reset", e));
            }
            slot.cost_ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        };
        let pairs = self.slots.iter_mut().zip(self.outcomes.iter_mut());
        let rows = last.final_obs.chunks_mut(d).zip(self.obs.chunks_mut(d));
        let data = actions.chunks(a).zip(rows);
        if self.parallel && n > 1 {
            run_with_affinity(pairs.zip(data).collect(), |item| item.0.0.cost_ns, work);
        } else {
            pairs.zip(data).for_each(work);
        }
        if let Some(i) = self.slots.iter().position(|s| s.error.is_some()) {
            let slot = &mut self.slots[i];
            if let Some((during, e)) = slot.error.take() {
                return Err(env_error(i, slot, during, e));
            }
        }
        last.rewards.clear();
        last.terminated.clear();
        last.truncated.clear();
        last.episodes.clear();
        for (i, (slot, out)) in self.slots.iter_mut().zip(&self.outcomes).enumerate() {
            slot.ret += f64::from(out.reward);
            slot.len += 1;
            last.rewards.push(out.reward);
            last.terminated.push(out.terminated);
            last.truncated.push(out.truncated && !out.terminated);
            if out.terminated || out.truncated {
                last.episodes.push(EpisodeRecord {
                    env_index: i,
                    episode_return: slot.ret,
                    length: slot.len,
                    success: out.info.success,
                    terminated: out.terminated,
                    scalars: out.info.scalars.clone(),
                    variant: slot.env.variant().map(str::to_owned),
                });
                slot.ret = 0.0;
                slot.len = 0;
            }
        }
        Ok(&self.last)
    }
}

/// Wraps the failure of `slot` (environment `index`) with its context.
fn env_error(index: usize, slot: &Slot, during: &'static str, source: EnvError) -> CoreError {
    let id = &slot.env.spec().id;
    CoreError::Env {
        env_index: index,
        env_step: slot.steps,
        during,
        env: slot
            .env
            .variant()
            .map_or_else(|| id.clone(), |v| format!("{id}/{v}")),
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Observes `[episode, step]`; env `k` terminates its episodes after `k + 2` steps.
    struct Counter {
        spec: EnvSpec,
        length: usize,
        episode: usize,
        step: usize,
    }

    impl Env for Counter {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
            if seed.is_some() {
                self.episode = 0;
            } else {
                self.episode += 1;
            }
            self.step = 0;
            obs.copy_from_slice(&[self.episode as f32, 0.0]);
            Ok(())
        }
        fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
            crate::env::check_finite_action(action)?;
            self.step += 1;
            obs.copy_from_slice(&[self.episode as f32, self.step as f32]);
            Ok(StepOutcome {
                reward: 1.0,
                terminated: self.step == self.length,
                info: crate::env::StepInfo {
                    success: None,
                    scalars: vec![("step", self.step as f64)],
                },
                ..StepOutcome::default()
            })
        }
        fn variant(&self) -> Option<&str> {
            Some(["a", "b", "c"][self.length - 2])
        }
    }

    #[test]
    fn affinity_scheduling_runs_every_item_once_on_any_pool() {
        for threads in [1, 2, 3, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            for n in [1, 2, 7, 64] {
                let runs: Vec<std::sync::atomic::AtomicUsize> =
                    (0..n).map(|_| Default::default()).collect();
                let items: Vec<usize> = (0..n).collect();
                pool.install(|| {
                    run_with_affinity(
                        items,
                        |&i| (i * 7919 % 13) as u64,
                        |i| {
                            runs[i].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        },
                    );
                });
                let counts: Vec<usize> = runs
                    .iter()
                    .map(|r| r.load(std::sync::atomic::Ordering::Relaxed))
                    .collect();
                assert_eq!(counts, vec![1; n], "threads {threads}, items {n}");
            }
        }
    }

    fn counters(parallel: bool) -> VecEnv {
        let envs = (0..3)
            .map(|k| {
                Box::new(Counter {
                    spec: EnvSpec::symmetric("counter", 2, 100.0, 1, 1.0, 10, 1.0),
                    length: k + 2,
                    episode: 0,
                    step: 0,
                }) as Box<dyn Env>
            })
            .collect();
        VecEnv::new(envs, parallel).expect("three counters")
    }

    #[test]
    fn finished_envs_reset_and_keep_their_final_observation() {
        for parallel in [false, true] {
            let mut v = counters(parallel);
            v.reset(0).expect("reset");
            v.step(&[0.0; 3]).expect("step 1");
            let s = v.step(&[0.0; 3]).expect("step 2");
            // Env 0 (length 2) ended: its final observation is the last step's, its next one the new episode's.
            assert_eq!(s.terminated, [true, false, false], "parallel {parallel}");
            assert_eq!(
                s.final_obs,
                [0.0, 2.0, 0.0, 2.0, 0.0, 2.0],
                "parallel {parallel}"
            );
            assert_eq!(s.episodes.len(), 1);
            assert_eq!((s.episodes[0].env_index, s.episodes[0].length), (0, 2));
            assert_eq!(s.episodes[0].scalar("step"), Some(2.0));
            assert_eq!(s.episodes[0].variant.as_deref(), Some("a"));
            assert_eq!(
                v.obs(),
                [1.0, 0.0, 0.0, 2.0, 0.0, 2.0],
                "parallel {parallel}"
            );
            let s = v.step(&[0.0; 3]).expect("step 3");
            assert_eq!(s.terminated, [false, true, false], "parallel {parallel}");
            assert_eq!(
                v.obs(),
                [1.0, 1.0, 1.0, 0.0, 0.0, 3.0],
                "parallel {parallel}"
            );
        }
    }

    #[test]
    fn a_failing_env_is_named_with_its_index_and_step() {
        for parallel in [false, true] {
            let mut v = counters(parallel);
            v.reset(0).expect("reset");
            v.step(&[0.0; 3]).expect("step 1");
            v.step(&[0.0; 3]).expect("step 2");
            let err = v
                .step(&[0.0, f32::NAN, 0.0])
                .expect_err("NaN action of env 1");
            match &err {
                CoreError::Env {
                    env_index,
                    env_step,
                    during,
                    env,
                    ..
                } => {
                    assert_eq!((*env_index, *env_step, *during), (1, 3, "step"));
                    assert_eq!(env, "counter/b");
                }
                other => panic!("unexpected error {other}"),
            }
            let msg = err.to_string();
            assert!(
                msg.contains("env 1") && msg.contains("step 3") && msg.contains("action[0] is NaN"),
                "{msg}"
            );
        }
    }
}
