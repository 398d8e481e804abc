//! Pieces the off-policy agents (SAC, DDPG) share: polyak-averaged target networks, the tanh-squashed Gaussian
//! policy's sample and log-density (Haarnoja et al. 2018, appendix C), scaling actions from `[-1, 1]` to the
//! env's bounds, critic inputs `[s, a]`, and the replay buffer in checkpoints.

use std::path::Path;

use ltc_core::{CoreError, CoreResult, ReplayBuffer, ReplayParts, SeedStream};
use rand_distr::{Distribution, Uniform};

use crate::nn::dense::{NamedTensor, load_tensors, save_tensors};

/// `target ← (1 − τ) · target + τ · source`, element-wise (τ = 1 copies, τ = 0 keeps).
pub fn polyak_update(target: &mut [f32], source: &[f32], tau: f32) {
    debug_assert_eq!(target.len(), source.len());
    for (t, &s) in target.iter_mut().zip(source) {
        *t = (1.0 - tau) * *t + tau * s;
    }
}

/// `log(1 − tanh(u)²)`, computed stably as `2 · (ln 2 − u − softplus(−2u))` (no cancellation for large |u|).
pub fn log_one_minus_tanh_sq(u: f32) -> f32 {
    let x = -2.0 * u;
    // softplus(x) = max(x, 0) + ln(1 + e^{−|x|})
    let softplus = x.max(0.0) + (-x.abs()).exp().ln_1p();
    2.0 * (std::f32::consts::LN_2 - u - softplus)
}

/// One action of a tanh-squashed diagonal Gaussian from its pre-squash noise `eps ~ N(0, I)`: `u = μ + σ · ε`,
/// `a = tanh(u)`, and `log π(a) = Σ_i [−ε_i²/2 − log σ_i − ln(2π)/2 − log(1 − tanh(u_i)²)]` (the Jacobian of the
/// squash). Writes `a` into `action` and returns `log π(a)`.
pub fn squashed_sample(mean: &[f32], log_std: &[f32], eps: &[f32], action: &mut [f32]) -> f32 {
    const HALF_LN_2PI: f32 = 0.918_938_5;
    let mut log_prob = 0.0;
    for i in 0..mean.len() {
        let u = mean[i] + log_std[i].exp() * eps[i];
        action[i] = u.tanh();
        log_prob += -0.5 * eps[i] * eps[i] - log_std[i] - HALF_LN_2PI - log_one_minus_tanh_sq(u);
    }
    log_prob
}

/// Maps `a ∈ [-1, 1]` to `[low, high]` linearly.
pub fn scale_action(a: f32, low: f32, high: f32) -> f32 {
    low + 0.5 * (a + 1.0) * (high - low)
}

/// Rows of squashed actions (`n × low.len()`, in `[-1, 1]`) scaled to the env's bounds `[low, high]` per column.
pub fn scale_rows(squashed: &[f32], low: &[f32], high: &[f32]) -> Vec<f32> {
    let a = low.len().max(1);
    squashed
        .iter()
        .enumerate()
        .map(|(i, &x)| scale_action(x, low[i % a], high[i % a]))
        .collect()
}

/// `n` warm-up actions drawn uniformly from `[-1, 1]` with `rng` (the off-policy agents' exploration before
/// learning starts, as SB3 samples its action space).
pub fn uniform_actions(n: usize, rng: &mut SeedStream) -> CoreResult<Vec<f32>> {
    let uniform = Uniform::new_inclusive(-1.0f32, 1.0)
        .map_err(|e| CoreError::Agent(format!("uniform warm-up actions: {e}")))?;
    Ok((0..n).map(|_| uniform.sample(rng)).collect())
}

/// Rows of `obs` (`width_o`) and `act` (`width_a`) side by side.
pub fn concat_rows(obs: &[f32], act: &[f32], width_o: usize, width_a: usize) -> Vec<f32> {
    let rows = obs.len() / width_o.max(1);
    let mut out = Vec::with_capacity(rows * (width_o + width_a));
    for r in 0..rows {
        out.extend_from_slice(&obs[r * width_o..(r + 1) * width_o]);
        out.extend_from_slice(&act[r * width_a..(r + 1) * width_a]);
    }
    out
}

/// Writes the replay buffer's arrays to `path`; returns its ring state `(pos, len)` for the JSON beside it.
pub fn save_replay(replay: &ReplayBuffer, path: &Path) -> CoreResult<(usize, usize)> {
    let p = replay.parts();
    let terminated: Vec<f32> = p
        .terminated
        .iter()
        .map(|&t| f32::from(u8::from(t)))
        .collect();
    let tensors = [
        NamedTensor::new("obs", vec![p.obs.len()], p.obs),
        NamedTensor::new("actions", vec![p.actions.len()], p.actions),
        NamedTensor::new("rewards", vec![p.rewards.len()], p.rewards),
        NamedTensor::new("next_obs", vec![p.next_obs.len()], p.next_obs),
        NamedTensor::new("terminated", vec![terminated.len()], &terminated),
    ];
    save_tensors(path, &tensors, None)?;
    Ok((p.pos, p.len))
}

/// Reads what [`save_replay`] wrote back into `replay` (of the same capacity and widths).
pub fn load_replay(
    replay: &mut ReplayBuffer,
    path: &Path,
    (pos, len): (usize, usize),
) -> CoreResult<()> {
    let file = load_tensors(path)?;
    let cur = replay.parts();
    let obs = file.get("obs", &[cur.obs.len()])?;
    let actions = file.get("actions", &[cur.actions.len()])?;
    let rewards = file.get("rewards", &[cur.rewards.len()])?;
    let next_obs = file.get("next_obs", &[cur.next_obs.len()])?;
    let terminated: Vec<bool> = file
        .get("terminated", &[cur.terminated.len()])?
        .iter()
        .map(|&t| t != 0.0)
        .collect();
    replay.restore(ReplayParts {
        obs: &obs,
        actions: &actions,
        rewards: &rewards,
        next_obs: &next_obs,
        terminated: &terminated,
        pos,
        len,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyak_mixes_by_tau() {
        let mut t = [1.0f32, 2.0];
        polyak_update(&mut t, &[3.0, 6.0], 0.25);
        assert_eq!(t, [1.5, 3.0]);
        polyak_update(&mut t, &[0.0, 0.0], 1.0);
        assert_eq!(t, [0.0, 0.0]);
    }

    #[test]
    fn stable_log_jacobian_matches_the_direct_formula_and_stays_finite() {
        for u in [-3.0f32, -0.5, 0.0, 0.7, 2.0] {
            let direct = (1.0 - f64::from(u).tanh().powi(2)).ln() as f32;
            assert!((log_one_minus_tanh_sq(u) - direct).abs() < 1e-5, "{u}");
        }
        // tanh(20)² rounds to 1 in f32: the direct formula gives −inf, the stable one ≈ 2(ln 2 − 20)
        assert!((log_one_minus_tanh_sq(20.0) - 2.0 * (std::f32::consts::LN_2 - 20.0)).abs() < 1e-4);
    }

    /// The squashed log-density integrates to 1 over (−1, 1) and equals the change-of-variables density
    /// `N(atanh a; μ, σ) / (1 − a²)` computed in f64.
    #[test]
    fn squashed_log_prob_matches_a_numerical_density() {
        let (mu, log_std) = (0.4f32, -0.3f32);
        let sigma = f64::from(log_std).exp();
        let n = 20_000;
        let mut integral = 0.0f64;
        for k in 0..n {
            let a = -1.0 + (k as f64 + 0.5) * 2.0 / n as f64;
            let u = a.atanh();
            let eps = ((u - f64::from(mu)) / sigma) as f32;
            let mut out = [0.0f32];
            let lp = squashed_sample(&[mu], &[log_std], &[eps], &mut out);
            assert!((f64::from(out[0]) - a).abs() < 1e-5);
            let z = (u - f64::from(mu)) / sigma;
            let want = (-0.5 * z * z).exp()
                / (sigma * (2.0 * std::f64::consts::PI).sqrt())
                / (1.0 - a * a);
            if want > 1e-3 {
                assert!(
                    ((f64::from(lp).exp() - want) / want).abs() < 1e-3,
                    "a = {a}"
                );
            }
            integral += f64::from(lp).exp() * 2.0 / n as f64;
        }
        assert!((integral - 1.0).abs() < 1e-3, "{integral}");
    }

    #[test]
    fn actions_scale_to_bounds() {
        assert_eq!(scale_action(-1.0, -2.0, 2.0), -2.0);
        assert_eq!(scale_action(1.0, -2.0, 2.0), 2.0);
        assert_eq!(scale_action(0.0, 0.0, 1.0), 0.5);
    }
}
