//! PPO's losses and their gradients as pure functions over plain slices (Schulman et al. 2017), so they can be
//! checked on hand-computed numbers and against burn's autodiff.

use super::policy::HALF_LN_2PI;

/// One minibatch as the loss sees it; `mean` and `actions` are `batch × act_dim` row-major, the rest per row.
#[derive(Debug, Clone, Copy)]
pub struct LossInputs<'a> {
    /// Policy means μ(s).
    pub mean: &'a [f32],
    /// log σ (`act_dim`).
    pub log_std: &'a [f32],
    /// Actions taken.
    pub actions: &'a [f32],
    /// log π_old(a|s) at collection time.
    pub old_log_probs: &'a [f32],
    /// Advantages.
    pub advantages: &'a [f32],
    /// V(s) now.
    pub values: &'a [f32],
    /// V(s) at collection time.
    pub old_values: &'a [f32],
    /// Value targets.
    pub returns: &'a [f32],
}

/// The weights and clipping of the total loss L = L_clip + c_v·L_V − c_e·H.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossCoefs {
    /// Surrogate clipping range ε.
    pub clip_eps: f32,
    /// Clip the value update to ±this around the old value (SB3/rsl_rl), or not.
    pub value_clip: Option<f32>,
    /// c_v.
    pub value_coef: f32,
    /// c_e.
    pub entropy_coef: f32,
}

/// ∂L/∂μ (`batch × act_dim`), ∂L/∂log σ (`act_dim`) and ∂L/∂V (`batch`); buffers are reused between calls.
#[derive(Debug, Clone, Default)]
pub struct LossGrads {
    /// ∂L/∂μ.
    pub d_mean: Vec<f32>,
    /// ∂L/∂log σ.
    pub d_log_std: Vec<f32>,
    /// ∂L/∂V.
    pub d_values: Vec<f32>,
}

/// The loss terms and diagnostics of one minibatch.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LossStats {
    /// L.
    pub loss: f64,
    /// L_clip.
    pub policy_loss: f64,
    /// L_V.
    pub value_loss: f64,
    /// H.
    pub entropy: f64,
    /// SB3's KL estimate mean((r − 1) − log r).
    pub approx_kl: f64,
    /// Fraction of rows with |r − 1| > ε.
    pub clip_fraction: f64,
}

/// log π(a|s) per row of a diagonal Gaussian with means `mean` and log-std `log_std`, written into `out`.
pub fn gaussian_log_probs(mean: &[f32], log_std: &[f32], actions: &[f32], out: &mut Vec<f32>) {
    let a = log_std.len().max(1);
    out.clear();
    out.extend(
        mean.chunks_exact(a)
            .zip(actions.chunks_exact(a))
            .map(|(m, x)| {
                m.iter()
                    .zip(x)
                    .zip(log_std)
                    .map(|((&mu, &x), &ls)| {
                        let z = (x - mu) / ls.exp();
                        -0.5 * z * z - ls - HALF_LN_2PI
                    })
                    .sum::<f32>()
            }),
    );
}

/// The clipped surrogate −mean(min(r·A, clip(r, 1−ε, 1+ε)·A)) with r = exp(log π − log π_old).
pub fn clipped_surrogate_loss(log_probs: &[f32], old: &[f32], adv: &[f32], clip_eps: f32) -> f64 {
    let n = log_probs.len().max(1) as f64;
    let s: f64 = (0..log_probs.len())
        .map(|i| {
            let r = (log_probs[i] - old[i]).exp();
            f64::from((r * adv[i]).min(r.clamp(1.0 - clip_eps, 1.0 + clip_eps) * adv[i]))
        })
        .sum();
    -s / n
}

/// The value loss mean((V − R)²), or with `clip_eps` mean(max((V − R)², (V_old + clip(V − V_old, ±ε) − R)²)).
pub fn value_loss(values: &[f32], returns: &[f32], old: &[f32], clip_eps: Option<f32>) -> f64 {
    let n = values.len().max(1) as f64;
    let s: f64 = (0..values.len())
        .map(|i| f64::from(value_term(values[i], returns[i], old[i], clip_eps).0))
        .sum();
    s / n
}

/// Per row: the value loss term and ∂term/∂V.
#[inline]
fn value_term(v: f32, ret: f32, old: f32, clip_eps: Option<f32>) -> (f32, f32) {
    let unclipped = (v - ret) * (v - ret);
    match clip_eps {
        None => (unclipped, 2.0 * (v - ret)),
        Some(eps) => {
            let vc = old + (v - old).clamp(-eps, eps);
            let clipped = (vc - ret) * (vc - ret);
            if unclipped >= clipped {
                (unclipped, 2.0 * (v - ret))
            } else {
                let inside = (v - old).abs() <= eps;
                (clipped, if inside { 2.0 * (vc - ret) } else { 0.0 })
            }
        }
    }
}

/// SB3's estimator of KL(π_old ‖ π): mean((r − 1) − log r).
pub fn approx_kl(log_probs: &[f32], old: &[f32]) -> f64 {
    let n = log_probs.len().max(1) as f64;
    let s: f64 = log_probs
        .iter()
        .zip(old)
        .map(|(&lp, &o)| {
            let lr = f64::from(lp - o);
            lr.exp() - 1.0 - lr
        })
        .sum();
    s / n
}

/// L = L_clip + c_v·L_V − c_e·H on one minibatch, with its gradient with respect to the policy means, log σ and
/// the values written into `grads`. `log_probs` is scratch.
pub fn ppo_loss(
    inp: &LossInputs<'_>,
    coefs: &LossCoefs,
    grads: &mut LossGrads,
    log_probs: &mut Vec<f32>,
) -> LossStats {
    let a = inp.log_std.len();
    let b = inp.values.len();
    let inv_b = 1.0 / b.max(1) as f32;
    gaussian_log_probs(inp.mean, inp.log_std, inp.actions, log_probs);
    let inv_std: Vec<f32> = inp.log_std.iter().map(|s| (-s).exp()).collect();
    grads.d_mean.resize(b * a, 0.0);
    grads.d_values.resize(b, 0.0);
    let mut d_log_std = vec![0.0f64; a];
    let (mut surr, mut vsum, mut clipped) = (0.0f64, 0.0f64, 0usize);
    for (i, &lp) in log_probs.iter().enumerate().take(b) {
        let r = (lp - inp.old_log_probs[i]).exp();
        let adv = inp.advantages[i];
        let (s1, s2) = (
            r * adv,
            r.clamp(1.0 - coefs.clip_eps, 1.0 + coefs.clip_eps) * adv,
        );
        surr += f64::from(s1.min(s2));
        clipped += usize::from((r - 1.0).abs() > coefs.clip_eps);
        // ∂L_clip/∂log π_i: the unclipped branch carries r·A; the clipped one is flat (it only wins outside the range).
        let d_lp = if s1 <= s2 { -adv * r * inv_b } else { 0.0 };
        let row = i * a..(i + 1) * a;
        let (mu, x) = (&inp.mean[row.clone()], &inp.actions[row.clone()]);
        for (j, dm) in grads.d_mean[row].iter_mut().enumerate() {
            let z = (x[j] - mu[j]) * inv_std[j];
            *dm = d_lp * z * inv_std[j];
            d_log_std[j] += f64::from(d_lp * (z * z - 1.0));
        }
        let (term, dv) = value_term(
            inp.values[i],
            inp.returns[i],
            inp.old_values[i],
            coefs.value_clip,
        );
        vsum += f64::from(term);
        grads.d_values[i] = coefs.value_coef * dv * inv_b;
    }
    grads.d_log_std.clear();
    grads
        .d_log_std
        .extend(d_log_std.iter().map(|&g| g as f32 - coefs.entropy_coef));
    let n = b.max(1) as f64;
    let entropy: f64 = inp
        .log_std
        .iter()
        .map(|&s| f64::from(s + 0.5 + HALF_LN_2PI))
        .sum();
    let (policy_loss, value_loss) = (-surr / n, vsum / n);
    LossStats {
        loss: policy_loss + f64::from(coefs.value_coef) * value_loss
            - f64::from(coefs.entropy_coef) * entropy,
        policy_loss,
        value_loss,
        entropy,
        approx_kl: approx_kl(log_probs, inp.old_log_probs),
        clip_fraction: clipped as f64 / n,
    }
}

/// Margin of [`bounds_loss`]'s soft bounds past the action bounds, as a fraction of their half-width (rl_games'
/// `soft_bound = 1.1` on actions in [−1, 1]).
pub const SOFT_BOUND: f32 = 1.1;

/// rl_games' bound loss `coef` · mean over rows of Σ_j max(μ_j − b⁺_j, 0)² + min(μ_j − b⁻_j, 0)², with
/// b± = (high + low)/2 ± [`SOFT_BOUND`] · (high − low)/2 per action; adds its gradient to `d_mean` (`mean`'s
/// layout) and returns the loss.
pub fn bounds_loss(mean: &[f32], low: &[f32], high: &[f32], coef: f32, d_mean: &mut [f32]) -> f64 {
    let a = low.len().max(1);
    let rows = (mean.len() / a).max(1);
    let scale = 2.0 * coef / rows as f32;
    let soft: Vec<(f32, f32)> = low
        .iter()
        .zip(high)
        .map(|(&l, &h)| {
            let (c, w) = ((h + l) / 2.0, SOFT_BOUND * (h - l) / 2.0);
            (c - w, c + w)
        })
        .collect();
    let mut sum = 0.0f64;
    for (mu, dm) in mean.chunks_exact(a).zip(d_mean.chunks_exact_mut(a)) {
        for ((&m, g), &(lo, hi)) in mu.iter().zip(dm.iter_mut()).zip(&soft) {
            let over = (m - hi).max(0.0) + (m - lo).min(0.0);
            sum += f64::from(over * over);
            *g += scale * over;
        }
    }
    f64::from(coef) * sum / rows as f64
}

/// Bi-DexHands' learning-rate rule: ÷1.5 above 2·target, ×1.5 below target/2, within `[lr_min, lr_max]`.
pub fn adapt_lr(lr: f64, kl: f64, desired_kl: f64, lr_min: f64, lr_max: f64) -> f64 {
    if kl > 2.0 * desired_kl {
        (lr / 1.5).max(lr_min)
    } else if kl < desired_kl / 2.0 && kl > 0.0 {
        (lr * 1.5).min(lr_max)
    } else {
        lr
    }
}
