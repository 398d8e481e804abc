//! SAC's losses as pure functions of network outputs (Haarnoja et al. 2018, as Stable-Baselines3 implements them).
//!
//! The actor outputs, per row, `[μ (act_dim), log σ (act_dim)]`; log σ is clamped to `[LOG_STD_MIN, LOG_STD_MAX]`
//! (no gradient where clamped). An action is `a = tanh(u)`, `u = μ + σ ε`, `ε ~ N(0, I)`, with
//! `log π(a|s) = Σ_i [−ε_i²/2 − log σ_i − ln(2π)/2 − log(1 − tanh²u_i)]`.

use crate::offpolicy::squashed_sample;

/// SB3's lower clamp of log σ.
pub const LOG_STD_MIN: f32 = -20.0;
/// SB3's upper clamp of log σ.
pub const LOG_STD_MAX: f32 = 2.0;

/// Squashed actions (`batch × act_dim`, in `[-1, 1]`) and their log-probabilities (`batch`) from actor outputs
/// `out` (`batch × 2·act_dim`) and noise `eps` (`batch × act_dim`).
pub fn squashed_actions(out: &[f32], eps: &[f32], act_dim: usize) -> (Vec<f32>, Vec<f32>) {
    let rows = eps.len() / act_dim.max(1);
    let mut actions = vec![0.0f32; rows * act_dim];
    let mut log_probs = Vec::with_capacity(rows);
    let mut log_std = vec![0.0f32; act_dim];
    for b in 0..rows {
        let row = &out[b * 2 * act_dim..(b + 1) * 2 * act_dim];
        let (mean, ls) = row.split_at(act_dim);
        for (l, &x) in log_std.iter_mut().zip(ls) {
            *l = x.clamp(LOG_STD_MIN, LOG_STD_MAX);
        }
        let e = &eps[b * act_dim..(b + 1) * act_dim];
        let a = &mut actions[b * act_dim..(b + 1) * act_dim];
        log_probs.push(squashed_sample(mean, &log_std, e, a));
    }
    (actions, log_probs)
}

/// ∂/∂(actor outputs) of the actor loss `mean_b [α · log π(a_b|s_b) − Q(s_b, a_b)]`, with `a_b` reparameterised by
/// `eps` and `dq_da` = ∂Q/∂a at those actions (`batch × act_dim`). Returns `batch × 2·act_dim` in the actor's output
/// layout. With `t = tanh u`: ∂a/∂μ = 1 − t², ∂a/∂log σ = (1 − t²) σ ε, ∂log π/∂μ = 2t, ∂log π/∂log σ = −1 + 2t σ ε.
pub fn actor_output_grads(
    out: &[f32],
    eps: &[f32],
    dq_da: &[f32],
    alpha: f32,
    act_dim: usize,
) -> Vec<f32> {
    let rows = eps.len() / act_dim.max(1);
    let scale = 1.0 / rows.max(1) as f32;
    let mut grads = vec![0.0f32; rows * 2 * act_dim];
    for b in 0..rows {
        for i in 0..act_dim {
            let (mu, raw_ls) = (out[b * 2 * act_dim + i], out[b * 2 * act_dim + act_dim + i]);
            let clamped = !(LOG_STD_MIN..=LOG_STD_MAX).contains(&raw_ls);
            let ls = raw_ls.clamp(LOG_STD_MIN, LOG_STD_MAX);
            let (sigma, e) = (ls.exp(), eps[b * act_dim + i]);
            let t = (mu + sigma * e).tanh();
            let g = dq_da[b * act_dim + i];
            let jac = 1.0 - t * t;
            grads[b * 2 * act_dim + i] = scale * (alpha * 2.0 * t - g * jac);
            grads[b * 2 * act_dim + act_dim + i] = if clamped {
                0.0
            } else {
                scale * (alpha * (-1.0 + 2.0 * t * sigma * e) - g * jac * sigma * e)
            };
        }
    }
    grads
}

/// Soft Bellman targets `y = r + γ (1 − d) (min(Q1', Q2') − α log π(a'|s'))` of a batch.
pub fn soft_targets(
    rewards: &[f32],
    terminated: &[f32],
    q1_next: &[f32],
    q2_next: &[f32],
    next_log_probs: &[f32],
    gamma: f32,
    alpha: f32,
) -> Vec<f32> {
    (0..rewards.len())
        .map(|b| {
            let v = q1_next[b].min(q2_next[b]) - alpha * next_log_probs[b];
            rewards[b] + gamma * (1.0 - terminated[b]) * v
        })
        .collect()
}

/// The critic loss `0.5 · Σ_k mean_b (Q_k − y)²` of one critic's outputs: returns its share of the loss and writes
/// ∂loss/∂Q_k into `grad`.
pub fn critic_loss(q: &[f32], targets: &[f32], grad: &mut Vec<f32>) -> f64 {
    let n = q.len().max(1) as f32;
    grad.clear();
    let mut loss = 0.0f64;
    for (&qi, &y) in q.iter().zip(targets) {
        let d = qi - y;
        loss += f64::from(0.5 * d * d / n);
        grad.push(d / n);
    }
    loss
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Q(a) = Σ_i c_i a_i + a_i²: its gradient is c_i + 2 a_i.
    fn toy_q(a: &[f32], c: &[f32]) -> f32 {
        a.iter().zip(c).map(|(x, ci)| ci * x + x * x).sum()
    }

    fn actor_loss(out: &[f32], eps: &[f32], c: &[f32], alpha: f32, act_dim: usize) -> f64 {
        let (a, lp) = squashed_actions(out, eps, act_dim);
        let rows = lp.len();
        (0..rows)
            .map(|b| {
                let q = toy_q(&a[b * act_dim..(b + 1) * act_dim], c);
                f64::from(alpha * lp[b] - q)
            })
            .sum::<f64>()
            / rows as f64
    }

    #[test]
    fn actor_gradients_match_finite_differences() {
        let act_dim = 2;
        // Two rows; the second row's second log σ is clamped (3.0 > 2): its gradient must be zero.
        let out = vec![0.3f32, -0.7, -0.5, 0.2, -1.1, 0.4, 0.1, 3.0];
        let eps = vec![0.8f32, -0.3, -1.2, 0.5];
        let c = [0.5f32, -0.25];
        let alpha = 0.3;
        let (a, _) = squashed_actions(&out, &eps, act_dim);
        let dq: Vec<f32> = a
            .chunks(act_dim)
            .flat_map(|row| {
                row.iter()
                    .zip(&c)
                    .map(|(x, ci)| ci + 2.0 * x)
                    .collect::<Vec<_>>()
            })
            .collect();
        let g = actor_output_grads(&out, &eps, &dq, alpha, act_dim);
        for j in 0..out.len() {
            let h = 1e-3f32;
            let (mut p, mut m) = (out.clone(), out.clone());
            p[j] += h;
            m[j] -= h;
            let fd = (actor_loss(&p, &eps, &c, alpha, act_dim)
                - actor_loss(&m, &eps, &c, alpha, act_dim))
                / (2.0 * f64::from(h));
            assert!(
                (fd - f64::from(g[j])).abs() < 2e-3,
                "output {j}: fd {fd}, analytic {}",
                g[j]
            );
        }
        assert_eq!(g[7], 0.0, "a clamped log σ gets no gradient");
    }

    #[test]
    fn targets_bootstrap_only_where_not_terminated() {
        let y = soft_targets(
            &[1.0, 1.0],
            &[0.0, 1.0],
            &[2.0, 2.0],
            &[3.0, 3.0],
            &[-1.0, -1.0],
            0.5,
            0.2,
        );
        // min(2, 3) − 0.2·(−1) = 2.2; y0 = 1 + 0.5·2.2 = 2.1; y1 = 1.
        assert!((y[0] - 2.1).abs() < 1e-6 && y[1] == 1.0, "{y:?}");
    }

    #[test]
    fn critic_loss_and_gradient() {
        let mut g = Vec::new();
        let l = critic_loss(&[1.0, 3.0], &[0.0, 1.0], &mut g);
        assert!((l - 0.5 * (1.0 + 4.0) / 2.0).abs() < 1e-9);
        assert_eq!(g, vec![0.5, 1.0]);
    }
}
