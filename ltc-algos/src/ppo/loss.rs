//! PPO's losses as free functions over tensors (Schulman et al. 2017), so they can be checked on hand-computed
//! numbers.

use burn::tensor::Tensor;

/// The clipped surrogate loss −mean(min(r·A, clip(r, 1−ε, 1+ε)·A)) with r = exp(log π − log π_old).
pub fn clipped_surrogate_loss(
    log_prob: Tensor<1>,
    old_log_prob: Tensor<1>,
    adv: Tensor<1>,
    clip_eps: f32,
) -> Tensor<1> {
    let ratio = (log_prob - old_log_prob).exp();
    let surr1 = ratio.clone() * adv.clone();
    let surr2 = ratio.clamp(1.0 - clip_eps, 1.0 + clip_eps) * adv;
    surr1.min_pair(surr2).mean().neg()
}

/// The value loss mean((V − R)²), or with `clip_eps` SB3/rsl_rl's clipped variant
/// mean(max((V − R)², (V_old + clip(V − V_old, ±ε) − R)²)).
pub fn value_loss(
    values: Tensor<1>,
    returns: Tensor<1>,
    old_values: Tensor<1>,
    clip_eps: Option<f32>,
) -> Tensor<1> {
    let unclipped = (values.clone() - returns.clone()).square();
    match clip_eps {
        None => unclipped.mean(),
        Some(eps) => {
            let clipped = old_values.clone() + (values - old_values).clamp(-eps, eps);
            unclipped.max_pair((clipped - returns).square()).mean()
        }
    }
}

/// SB3's estimator of KL(π_old ‖ π): mean((r − 1) − log r).
pub fn approx_kl(log_prob: Tensor<1>, old_log_prob: Tensor<1>) -> Tensor<1> {
    let log_ratio = log_prob - old_log_prob;
    (log_ratio.clone().exp().sub_scalar(1.0) - log_ratio).mean()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{cpu_device, to_vec, vector};

    fn scalar(t: Tensor<1>) -> f32 {
        to_vec(t).expect("scalar")[0]
    }

    #[test]
    fn clipped_surrogate_on_hand_computed_numbers() {
        let dev = cpu_device();
        // ratios e^{0.5} = 1.6487, e^{-0.5} = 0.6065, e^{0} = 1, e^{0.1} = 1.1052
        let lp = vector(&[0.5, -0.5, 0.0, 0.1], &dev);
        let old = vector(&[0.0; 4], &dev);
        let adv = vector(&[1.0, 1.0, -2.0, -1.0], &dev);
        // min(r A, clip(r) A): [min(1.6487, 1.2), min(0.6065, 0.8), min(-2, -2), min(-1.1052, -1.1052)]
        let want = -(1.2 + 0.606_530_66 - 2.0 - 1.105_170_9) / 4.0;
        let got = scalar(clipped_surrogate_loss(lp, old, adv, 0.2));
        assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    }

    #[test]
    fn negative_advantage_clips_below() {
        let dev = cpu_device();
        // r = e^{-1} = 0.3679 < 0.8 with A = -1: min(-0.3679, -0.8) = -0.8 → loss 0.8
        let got = scalar(clipped_surrogate_loss(
            vector(&[-1.0], &dev),
            vector(&[0.0], &dev),
            vector(&[-1.0], &dev),
            0.2,
        ));
        assert!((got - 0.8).abs() < 1e-6, "{got}");
    }

    #[test]
    fn value_loss_plain_and_clipped() {
        let dev = cpu_device();
        let v = vector(&[1.0, 3.0], &dev);
        let r = vector(&[0.0, 0.0], &dev);
        let old = vector(&[0.0, 2.0], &dev);
        assert!((scalar(value_loss(v.clone(), r.clone(), old.clone(), None)) - 5.0).abs() < 1e-6);
        // clipped values: [0 + clip(1) = 0.2, 2 + clip(1) = 2.2] → max(1, 0.04) = 1, max(9, 4.84) = 9
        assert!((scalar(value_loss(v, r, old, Some(0.2))) - 5.0).abs() < 1e-6);
        let v2 = vector(&[-1.0], &dev);
        let got = scalar(value_loss(
            v2,
            vector(&[-0.5], &dev),
            vector(&[0.0], &dev),
            Some(0.2),
        ));
        // unclipped 0.25, clipped (-0.2 + 0.5)² = 0.09 → 0.25
        assert!((got - 0.25).abs() < 1e-6);
    }

    #[test]
    fn kl_estimate_is_zero_for_equal_policies_and_positive_otherwise() {
        let dev = cpu_device();
        assert!(
            scalar(approx_kl(
                vector(&[0.3, -0.2], &dev),
                vector(&[0.3, -0.2], &dev)
            ))
            .abs()
                < 1e-7
        );
        let k = scalar(approx_kl(vector(&[0.1], &dev), vector(&[0.0], &dev)));
        assert!((k - (0.1f32.exp() - 1.0 - 0.1)).abs() < 1e-6);
    }

    #[test]
    fn adaptive_lr_rule() {
        assert!((adapt_lr(3e-4, 0.05, 0.016, 1e-5, 1e-2) - 2e-4).abs() < 1e-12);
        assert!((adapt_lr(3e-4, 0.001, 0.016, 1e-5, 1e-2) - 4.5e-4).abs() < 1e-12);
        assert_eq!(adapt_lr(3e-4, 0.016, 0.016, 1e-5, 1e-2), 3e-4);
        assert_eq!(adapt_lr(1e-5, 1.0, 0.016, 1e-5, 1e-2), 1e-5);
        assert_eq!(adapt_lr(1e-2, 1e-4, 0.016, 1e-5, 1e-2), 1e-2);
    }
}
