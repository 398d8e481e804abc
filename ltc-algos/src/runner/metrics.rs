//! The rows of `metrics.csv`. Every row has the same columns; a value that does not apply to a row (an evaluation
//! column between evaluations, a success column of an environment that reports none) is blank, never zero.
//!
//! Columns: `step`, `wall_s`, `episodes`, `return_mean`, `return_std`, `episode_length`, `success_rate` (training,
//! last 100 episodes); `eval_return_mean`, `eval_return_std`, `eval_success_rate` (the task's success flag),
//! `eval_success_return` (success by return threshold, the paper's metric), `eval_success_distance` (by final
//! distance), `eval_success_caught` (by return threshold, and held by the catcher alone at the time limit
//! after a flight), `eval_goal_dist` (mean final goal distance, m), `eval_episode_length`, `eval_episodes`,
//! `eval_reset_cause_0` … `eval_reset_cause_7` (episodes per reset-cause code; 0: not reset early), `eval_final`
//! (1 on the final evaluation's row); then the agent's update statistics and `env_steps_per_s`.

use ltc_core::{Record, Value, info_keys};

use super::RunState;
use super::eval::{EvalResult, mean_std};

fn num(x: Option<f64>) -> Value {
    match x {
        Some(v) if v.is_finite() => Value::Float(v),
        _ => Value::Empty,
    }
}

fn int(x: Option<usize>) -> Value {
    x.map_or(Value::Empty, |v| Value::Int(v as i64))
}

/// The evaluation columns (blank without `eval`).
fn eval_columns(eval: Option<&EvalResult>, is_final: bool) -> Record {
    let mut row: Record = vec![
        ("eval_return_mean".into(), num(eval.map(|e| e.return_mean))),
        ("eval_return_std".into(), num(eval.map(|e| e.return_std))),
        (
            "eval_success_rate".into(),
            num(eval.and_then(|e| e.success_rate)),
        ),
        (
            "eval_success_return".into(),
            num(eval.and_then(|e| e.success_return_rate)),
        ),
        (
            "eval_success_distance".into(),
            num(eval.and_then(|e| e.success_distance_rate)),
        ),
        (
            "eval_success_caught".into(),
            num(eval.and_then(|e| e.success_caught_rate)),
        ),
        (
            "eval_goal_dist".into(),
            num(eval.and_then(|e| e.goal_dist_mean)),
        ),
        (
            "eval_episode_length".into(),
            num(eval.map(|e| e.episode_length_mean)),
        ),
        ("eval_episodes".into(), int(eval.map(|e| e.returns.len()))),
    ];
    let causes = eval.and_then(|e| e.reset_causes.as_ref());
    for code in 0..info_keys::RESET_CAUSE_CODES {
        row.push((
            format!("eval_reset_cause_{code}"),
            int(causes.and_then(|c| c.get(code).copied())),
        ));
    }
    row.push((
        "eval_final".into(),
        if is_final {
            Value::Int(1)
        } else {
            Value::Empty
        },
    ));
    row
}

/// One metrics row: training statistics of `state`, the evaluation columns and the update statistics `stats`.
pub(crate) fn metrics_row(
    state: &RunState,
    wall: f64,
    sps: f64,
    eval: Option<&EvalResult>,
    is_final: bool,
    stats: &[(String, f64)],
) -> Record {
    let returns: Vec<f64> = state.recent_returns.iter().copied().collect();
    let (rm, rs) = mean_std(&returns);
    let lens: Vec<f64> = state.recent_lengths.iter().map(|&l| l as f64).collect();
    let succ = (!state.recent_success.is_empty()).then(|| {
        state.recent_success.iter().filter(|&&s| s).count() as f64
            / state.recent_success.len() as f64
    });
    let mut row: Record = vec![
        ("step".into(), Value::Int(state.env_steps as i64)),
        ("wall_s".into(), Value::Float(wall)),
        ("episodes".into(), Value::Int(state.episodes as i64)),
        ("return_mean".into(), num(Some(rm))),
        ("return_std".into(), num(Some(rs))),
        ("episode_length".into(), num(Some(mean_std(&lens).0))),
        ("success_rate".into(), num(succ)),
    ];
    row.extend(eval_columns(eval, is_final));
    row.extend(stats.iter().map(|(k, v)| (k.clone(), num(Some(*v)))));
    row.push(("env_steps_per_s".into(), Value::Float(sps)));
    row
}
