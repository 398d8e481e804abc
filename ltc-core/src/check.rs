//! `check_env`: a conformance test for [`Env`] implementations, in the spirit of SB3's env checker.

use rand::RngExt;

use crate::env::Env;
use crate::error::{CoreError, CoreResult};
use crate::seed::rng_for;

/// What [`check_env`] observed.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Steps taken in total.
    pub steps: usize,
    /// Episodes completed.
    pub episodes: usize,
    /// Episodes that ended by truncation exactly at the horizon.
    pub truncated_at_horizon: usize,
}

fn fail(msg: String) -> CoreError {
    CoreError::EnvCheck(msg)
}

fn check_spec(env: &dyn Env) -> CoreResult<()> {
    let s = env.spec();
    let lens = [
        s.obs_low.len(),
        s.obs_high.len(),
        s.act_low.len(),
        s.act_high.len(),
    ];
    if lens != [s.obs_dim, s.obs_dim, s.act_dim, s.act_dim] {
        return Err(fail(format!(
            "bounds have lengths {lens:?} for dims ({}, {})",
            s.obs_dim, s.act_dim
        )));
    }
    if s.act_low
        .iter()
        .zip(&s.act_high)
        .any(|(l, h)| !(l.is_finite() && h.is_finite() && l < h))
    {
        return Err(fail("action bounds must be finite with low < high".into()));
    }
    if s.max_episode_steps == 0 {
        return Err(fail("max_episode_steps is 0".into()));
    }
    let mut next = 0;
    for g in &s.obs_groups {
        if g.range.start != next || g.range.end <= g.range.start {
            return Err(fail(format!(
                "observation group `{}` has range {:?}; expected to start at {next}",
                g.name, g.range
            )));
        }
        next = g.range.end;
    }
    if next != s.obs_dim {
        return Err(fail(format!(
            "observation groups cover 0..{next}, but obs_dim is {}",
            s.obs_dim
        )));
    }
    Ok(())
}

fn check_obs(env: &dyn Env, obs: &[f32], when: &str) -> CoreResult<()> {
    let s = env.spec();
    for (i, ((&x, &lo), &hi)) in obs.iter().zip(&s.obs_low).zip(&s.obs_high).enumerate() {
        if !x.is_finite() {
            return Err(fail(format!("{when}: observation[{i}] is {x}")));
        }
        if x < lo || x > hi {
            return Err(fail(format!(
                "{when}: observation[{i}] = {x} is outside [{lo}, {hi}]"
            )));
        }
    }
    Ok(())
}

/// Runs `env` for `episodes` episodes with random actions (uniform in the bounds, and the bounds themselves) and
/// checks: the spec is consistent, observations are finite and within bounds, rewards are finite, `reset(Some(s))`
/// is deterministic (same seed → same first observation and same trajectory), and episodes that do not terminate
/// are truncated exactly at `max_episode_steps`, and a step with a NaN action value is an error (not clipped or
/// replaced).
pub fn check_env(env: &mut dyn Env, seed: u64, episodes: usize) -> CoreResult<CheckReport> {
    check_spec(env)?;
    let (d, a, horizon) = (
        env.spec().obs_dim,
        env.spec().act_dim,
        env.spec().max_episode_steps,
    );
    let (lo, hi) = (env.spec().act_low.clone(), env.spec().act_high.clone());
    let mut rng = rng_for(seed, "check_env", 0);
    let mut obs = vec![0.0; d];
    let mut report = CheckReport {
        steps: 0,
        episodes: 0,
        truncated_at_horizon: 0,
    };
    for ep in 0..episodes {
        env.reset(Some(seed.wrapping_add(ep as u64)), &mut obs)
            .map_err(|e| fail(format!("episode {ep}, reset: {e}")))?;
        check_obs(env, &obs, "reset")?;
        for t in 0..horizon + 1 {
            let act: Vec<f32> = match t % 10 {
                0 => lo.clone(),
                1 => hi.clone(),
                _ => lo
                    .iter()
                    .zip(&hi)
                    .map(|(&l, &h)| rng.random_range(l..h))
                    .collect(),
            };
            let out = env
                .step(&act, &mut obs)
                .map_err(|e| fail(format!("episode {ep}, step {t}: {e}")))?;
            report.steps += 1;
            check_obs(env, &obs, &format!("episode {ep}, step {t}"))?;
            if !out.reward.is_finite() {
                return Err(fail(format!(
                    "episode {ep}, step {t}: reward is {}",
                    out.reward
                )));
            }
            if out.terminated || out.truncated {
                if out.truncated && !out.terminated {
                    if t + 1 != horizon {
                        return Err(fail(format!(
                            "episode {ep} truncated after {} steps; horizon is {horizon}",
                            t + 1
                        )));
                    }
                    report.truncated_at_horizon += 1;
                }
                report.episodes += 1;
                break;
            }
            if t + 1 == horizon + 1 {
                return Err(fail(format!(
                    "episode {ep} ran past its horizon of {horizon} steps"
                )));
            }
        }
    }
    check_determinism(env, seed, a)?;
    check_rejects_nan_action(env, seed)?;
    Ok(report)
}

fn check_determinism(env: &mut dyn Env, seed: u64, act_dim: usize) -> CoreResult<()> {
    let d = env.spec().obs_dim;
    let steps = env.spec().max_episode_steps.min(20);
    let run = |env: &mut dyn Env| -> CoreResult<Vec<f32>> {
        let mut obs = vec![0.0; d];
        env.reset(Some(seed ^ 0xDEAD_BEEF), &mut obs)
            .map_err(|e| fail(format!("determinism run, reset: {e}")))?;
        let mut trace = obs.clone();
        for t in 0..steps {
            let act: Vec<f32> = (0..act_dim)
                .map(|i| (0.3 * (t + i) as f32).sin() * 0.5)
                .collect();
            let out = env
                .step(&act, &mut obs)
                .map_err(|e| fail(format!("determinism run, step {t}: {e}")))?;
            trace.extend_from_slice(&obs);
            trace.push(out.reward);
            if out.terminated || out.truncated {
                break;
            }
        }
        Ok(trace)
    };
    let first = run(env)?;
    let second = run(env)?;
    if first != second {
        return Err(fail(
            "reset with the same seed and the same actions gave different trajectories".into(),
        ));
    }
    Ok(())
}

fn check_rejects_nan_action(env: &mut dyn Env, seed: u64) -> CoreResult<()> {
    let spec = env.spec();
    let mut obs = vec![0.0; spec.obs_dim];
    let mut act: Vec<f32> = spec
        .act_low
        .iter()
        .zip(&spec.act_high)
        .map(|(l, h)| 0.5 * (l + h))
        .collect();
    let Some(last) = act.len().checked_sub(1) else {
        return Ok(());
    };
    act[last] = f32::NAN;
    env.reset(Some(seed), &mut obs)
        .map_err(|e| fail(format!("NaN-action check, reset: {e}")))?;
    if env.step(&act, &mut obs).is_ok() {
        return Err(fail(format!(
            "a step with action[{last}] = NaN succeeded; a non-finite action must be an error"
        )));
    }
    env.reset(Some(seed), &mut obs)
        .map_err(|e| fail(format!("reset after the NaN-action check: {e}")))
}
