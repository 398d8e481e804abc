//! The loop's schedule (periodic evaluations and checkpoints, the final evaluation), its behaviour on env errors,
//! and the evaluation protocol, with a scripted env and an agent whose action is its update count.

use std::sync::{Arc, Mutex};

use ltc_core::{
    CoreError, Env, EnvError, EnvSpec, MemoryRecorder, Record, StepInfo, StepOutcome, UpdateStats,
    Value,
};

use super::*;

/// Episodes of `lengths[k % len]` steps (truncated); reward = action; reports `success_return` = 1 for episodes
/// longer than 1 step, `goal_dist` = 1 / length and `reset_cause` 3 for one-step episodes (else 0). Fails at its
/// step `fail_at`.
struct Scripted {
    spec: EnvSpec,
    lengths: Vec<usize>,
    name: &'static str,
    episode: usize,
    t: usize,
    steps: u64,
    fail_at: Option<u64>,
}

impl Scripted {
    fn boxed(lengths: &[usize], name: &'static str, fail_at: Option<u64>) -> Box<dyn Env> {
        Box::new(Self {
            spec: EnvSpec::symmetric("scripted", 1, 10.0, 1, 100.0, 10, 1.0),
            lengths: lengths.to_vec(),
            name,
            episode: 0,
            t: 0,
            steps: 0,
            fail_at,
        })
    }
}

impl Env for Scripted {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        if seed.is_some() {
            self.episode = 0;
        } else {
            self.episode += 1;
        }
        self.t = 0;
        obs[0] = 0.0;
        Ok(())
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        self.steps += 1;
        if self.fail_at == Some(self.steps) {
            return Err(EnvError::new("scripted failure"));
        }
        self.t += 1;
        obs[0] = self.t as f32;
        let len = self.lengths[self.episode % self.lengths.len()];
        let end = self.t >= len;
        Ok(StepOutcome {
            reward: action[0],
            terminated: false,
            truncated: end,
            info: StepInfo {
                success: Some(len > 1),
                scalars: vec![
                    ("goal_dist", 1.0 / len as f64),
                    ("reset_cause", if len == 1 { 3.0 } else { 0.0 }),
                    ("success_return", if len > 1 { 1.0 } else { 0.0 }),
                    ("success_caught", if len > 5 { 1.0 } else { 0.0 }),
                ],
            },
        })
    }
    fn variant(&self) -> Option<&str> {
        Some(self.name)
    }
}

/// Acts with its update count; ready after `num_steps` observed vector steps; records the update count at every
/// save.
struct Counting {
    num_steps: usize,
    /// Report the first rollout as a warm-up.
    warmup: bool,
    stored: usize,
    updates: u64,
    saves: Arc<Mutex<Vec<u64>>>,
}

impl Agent for Counting {
    fn name(&self) -> &str {
        "counting"
    }
    fn act(&mut self, obs: &[f32], _mode: ActMode) -> CoreResult<Vec<f32>> {
        Ok(vec![self.updates as f32; obs.len()])
    }
    fn observe(&mut self, _t: &Transition<'_>) -> CoreResult<()> {
        self.stored += 1;
        Ok(())
    }
    fn ready(&self) -> bool {
        self.stored >= self.num_steps
    }
    fn warming_up(&self) -> bool {
        self.warmup && self.updates == 0
    }
    fn update(&mut self) -> CoreResult<UpdateStats> {
        self.stored = 0;
        self.updates += 1;
        Ok(vec![("updates", self.updates as f64)])
    }
    fn save(&self, dir: &Path) -> CoreResult<()> {
        self.saves.lock().expect("lock").push(self.updates);
        save_json(&dir.join("counting.json"), &self.updates)
    }
    fn load(&mut self, dir: &Path) -> CoreResult<()> {
        self.updates = load_json(&dir.join("counting.json"))?;
        Ok(())
    }
}

fn envs(fail_at: Option<u64>) -> VecEnv {
    VecEnv::new(
        vec![
            Scripted::boxed(&[3], "a", None),
            Scripted::boxed(&[3], "b", fail_at),
        ],
        false,
    )
    .expect("envs")
}

fn settings(total: u64, eval_every: u64, checkpoint_every: u64) -> RunSettings {
    RunSettings {
        total_env_steps: total,
        eval_every_steps: eval_every,
        checkpoint_every_steps: checkpoint_every,
        log_every_steps: 1000,
        eval_episodes: 2,
        eval_deterministic: true,
        reset_at_checkpoints: false,
        keep_checkpoints: 2,
    }
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ltc-runner-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Trains the counting agent (2 envs × 3 steps = 6 env steps per update); returns the result, the rows and the
/// update counts at each save.
fn run(
    s: &RunSettings,
    fail_at: Option<u64>,
    ckpt: &Path,
) -> (CoreResult<TrainOutcome>, Vec<Record>, Vec<u64>) {
    run_with_rollout(s, fail_at, ckpt, 3, false)
}

/// [`run`] with an update every `num_steps` vector steps (2 envs: `2 · num_steps` env steps), the first rollout a
/// warm-up when `warmup`.
fn run_with_rollout(
    s: &RunSettings,
    fail_at: Option<u64>,
    ckpt: &Path,
    num_steps: usize,
    warmup: bool,
) -> (CoreResult<TrainOutcome>, Vec<Record>, Vec<u64>) {
    let saves = Arc::new(Mutex::new(Vec::new()));
    let mut agent = Counting {
        num_steps,
        warmup,
        stored: 0,
        updates: 0,
        saves: Arc::clone(&saves),
    };
    let mut rec = MemoryRecorder::default();
    let hooks = RunHooks {
        recorder: &mut rec,
        checkpoint_dir: Some(ckpt.to_owned()),
        progress: &mut |_| {},
    };
    let (mut env, mut eval_env) = (envs(fail_at), envs(None));
    let out = train(
        &mut agent,
        &mut env,
        &mut eval_env,
        s,
        7,
        RunState::default(),
        hooks,
    );
    let saves = saves.lock().expect("lock").clone();
    (out, rec.rows, saves)
}

fn col(row: &Record, name: &str) -> Value {
    row.iter()
        .find(|(k, _)| k == name)
        .map(|(_, v)| v.clone())
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn evaluations_and_checkpoints_follow_intervals_that_are_not_multiples_of_the_rollout() {
    let dir = temp("schedule");
    // Updates at 6, 12, …, 36; the budget of 40 ends two vector steps into the next rollout.
    let (out, rows, saves) = run(&settings(40, 10, 14), None, &dir);
    let out = out.expect("train");
    let steps: Vec<Value> = rows.iter().map(|r| col(r, "step")).collect();
    assert_eq!(
        steps,
        [12, 24, 30, 40].map(Value::Int),
        "eval rows after 10, 20, 30, then the final one"
    );
    // The eval return is the update count the policy had (reward = action = updates, 3 steps per episode).
    let evals: Vec<Value> = rows.iter().map(|r| col(r, "eval_return_mean")).collect();
    assert_eq!(evals, [6.0, 12.0, 15.0, 18.0].map(Value::Float));
    assert_eq!(
        out.final_eval.return_mean, 18.0,
        "the final evaluation follows the last update"
    );
    let finals: Vec<Value> = rows.iter().map(|r| col(r, "eval_final")).collect();
    assert_eq!(
        finals,
        [Value::Empty, Value::Empty, Value::Empty, Value::Int(1)]
    );
    assert_eq!(
        saves,
        [3, 5, 6],
        "checkpoints after 14 and 28, then the final one"
    );
    let header: Vec<&String> = rows[0].iter().map(|(k, _)| k).collect();
    assert!(
        rows.iter()
            .all(|r| r.iter().map(|(k, _)| k).eq(header.iter().copied()))
    );
    assert_eq!(
        load_run_state(&dir)
            .expect("state")
            .expect("saved")
            .env_steps,
        40
    );
    // keep_checkpoints = 2: the one before the final one stays beside it, under its step; none older.
    let history = checkpoint_history(&dir).expect("history");
    assert_eq!(history.len(), 1, "{history:?}");
    let (steps, kept) = &history[0];
    assert!(*steps > 14 && *steps < 40, "{steps}");
    assert_eq!(
        load_run_state(kept)
            .expect("state")
            .expect("saved")
            .env_steps,
        *steps
    );
    let _ = std::fs::remove_dir_all(dir);
    for (_, p) in history {
        let _ = std::fs::remove_dir_all(p);
    }
}

#[test]
fn an_env_error_stops_the_run_and_keeps_the_last_good_checkpoint() {
    let dir = temp("failure");
    let mut s = settings(100, 0, 12);
    s.log_every_steps = 6;
    // Env 1 fails at its 20th step (the vector's 20th: env steps 38 to 40); the last update before it is at 36.
    let (out, rows, saves) = run(&s, Some(20), &dir);
    let err = out.expect_err("the env failure ends the run");
    assert!(
        matches!(
            err,
            CoreError::Env {
                env_index: 1,
                env_step: 20,
                ..
            }
        ),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("env 1 (scripted/b)")
            && msg.contains("step 20")
            && msg.contains("scripted failure"),
        "{msg}"
    );
    assert_eq!(
        saves,
        [2, 4, 6],
        "checkpoints at 12, 24, 36 and none after the failure"
    );
    assert_eq!(
        load_run_state(&dir)
            .expect("state")
            .expect("kept")
            .env_steps,
        36
    );
    assert_eq!(rows.last().map(|r| col(r, "step")), Some(Value::Int(36)));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn evaluation_counts_a_fixed_number_of_episodes_per_env() {
    // Env "fail" ends every episode after 1 step (a failure); env "win" after 10 (a success).
    let mut env = VecEnv::new(
        vec![
            Scripted::boxed(&[1], "fail", None),
            Scripted::boxed(&[10], "win", None),
        ],
        false,
    )
    .expect("envs");
    let mut agent = Counting {
        num_steps: 1,
        warmup: false,
        stored: 0,
        updates: 2,
        saves: Arc::default(),
    };
    let e = evaluate(&mut agent, &mut env, 6, ActMode::Deterministic, 0).expect("eval");
    // The first 6 episodes to finish would all be failures (success 0); each env's own 3 give exactly 1/2.
    assert_eq!(e.returns, [2.0, 2.0, 2.0, 20.0, 20.0, 20.0]);
    assert_eq!(e.success_return_rate, Some(0.5));
    assert_eq!(e.success_rate, Some(0.5));
    assert_eq!(e.success_distance_rate, None, "not reported by the env");
    assert_eq!(e.success_caught_rate, Some(0.5));
    assert_eq!(e.episode_length_mean, 5.5);
    assert!((e.goal_dist_mean.expect("reported") - 0.55).abs() < 1e-12);
    let mut causes = vec![0; ltc_core::info_keys::RESET_CAUSE_CODES];
    (causes[0], causes[3]) = (3, 3);
    assert_eq!(e.reset_causes, Some(causes));
    let rows: Vec<(&str, usize, Option<f64>)> = e
        .per_variant
        .iter()
        .map(|v| (v.variant.as_str(), v.episodes, v.success_rate))
        .collect();
    assert_eq!(rows, [("fail", 3, Some(0.0)), ("win", 3, Some(1.0))]);
    // An odd count: env 0 runs one more.
    let e = evaluate(&mut agent, &mut env, 3, ActMode::Deterministic, 0).expect("eval");
    assert_eq!(e.returns, [2.0, 2.0, 20.0]);
}

#[test]
fn an_env_that_never_ends_its_episodes_fails_the_evaluation() {
    struct Endless(EnvSpec);
    impl Env for Endless {
        fn spec(&self) -> &EnvSpec {
            &self.0
        }
        fn reset(&mut self, _: Option<u64>, _: &mut [f32]) -> Result<(), EnvError> {
            Ok(())
        }
        fn step(&mut self, _: &[f32], _: &mut [f32]) -> Result<StepOutcome, EnvError> {
            Ok(StepOutcome::default())
        }
    }
    let spec = EnvSpec::symmetric("endless", 1, 1.0, 1, 1.0, 5, 1.0);
    let mut env = VecEnv::new(vec![Box::new(Endless(spec)) as Box<dyn Env>], false).expect("env");
    let mut agent = Counting {
        num_steps: 1,
        warmup: false,
        stored: 0,
        updates: 0,
        saves: Arc::default(),
    };
    let err = evaluate(&mut agent, &mut env, 2, ActMode::Deterministic, 0).expect_err("endless");
    assert!(
        err.to_string().contains("finished 0 of its 2 episodes"),
        "{err}"
    );
}

#[test]
fn quotas_split_the_episodes_evenly() {
    let q: Vec<usize> = (0..4).map(|i| episode_quota(10, 4, i)).collect();
    assert_eq!(q, [3, 3, 2, 2]);
    assert_eq!((0..3).map(|i| episode_quota(2, 3, i)).sum::<usize>(), 2);
}

#[test]
fn rows_due_before_the_first_update_are_written_with_blank_update_statistics() {
    let dir = temp("warmup");
    // The first update comes after 20 env steps (a warm-up, as an off-policy agent's); a row is due every 4.
    let mut s = settings(46, 0, 0);
    s.log_every_steps = 4;
    let (out, rows, _) = run_with_rollout(&s, None, &dir, 10, true);
    out.expect("train");
    let steps: Vec<Value> = rows.iter().map(|r| col(r, "step")).collect();
    assert_eq!(
        steps,
        [4, 8, 12, 16, 20, 40, 46].map(Value::Int),
        "four warm-up rows, one per update, the final one"
    );
    let updates: Vec<Value> = rows.iter().map(|r| col(r, "updates")).collect();
    assert_eq!(
        updates,
        [
            Value::Empty,
            Value::Empty,
            Value::Empty,
            Value::Empty,
            Value::Float(1.0),
            Value::Float(2.0),
            Value::Float(2.0)
        ]
    );
    let header: Vec<&String> = rows[0].iter().map(|(k, _)| k).collect();
    assert!(
        rows.iter()
            .all(|r| r.iter().map(|(k, _)| k).eq(header.iter().copied())),
        "one header for every row"
    );
    // Episodes of 3 steps on 2 envs: by step 12 (6 vector steps) each env finished 2.
    assert_eq!(col(&rows[2], "episodes"), Value::Int(4));
    // An on-policy agent's first rollout is no warm-up: its rows follow updates only.
    let (out, rows, _) = run_with_rollout(&s, None, &temp("no-warmup"), 10, false);
    out.expect("train");
    let steps: Vec<Value> = rows.iter().map(|r| col(r, "step")).collect();
    assert_eq!(steps, [20, 40, 46].map(Value::Int));
}
