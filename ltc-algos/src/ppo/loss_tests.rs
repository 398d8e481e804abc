//! PPO's loss on hand-computed numbers, and its hand-written gradient against burn's autodiff on the same weights.

use burn::module::{Module, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use rand_distr::{Distribution, StandardNormal};

use ltc_core::rng_for;

use super::loss::*;
use super::{ActorCritic, HALF_LN_2PI, PpoConfig};
use crate::nn::dense::Network;
use crate::nn::{Activation, Mlp, from_rows, to_vec, train_device, vector};

#[test]
fn clipped_surrogate_on_hand_computed_numbers() {
    // ratios e^{0.5} = 1.6487, e^{-0.5} = 0.6065, e^{0} = 1, e^{0.1} = 1.1052
    let (lp, old, adv) = ([0.5, -0.5, 0.0, 0.1], [0.0; 4], [1.0, 1.0, -2.0, -1.0]);
    // min(r A, clip(r) A): [min(1.6487, 1.2), min(0.6065, 0.8), min(-2, -2), min(-1.1052, -1.1052)]
    let want = -(1.2 + 0.606_530_66 - 2.0 - 1.105_170_9) / 4.0;
    let got = clipped_surrogate_loss(&lp, &old, &adv, 0.2);
    assert!((got - want).abs() < 1e-6, "{got} vs {want}");
}

#[test]
fn negative_advantage_clips_below() {
    // r = e^{-1} = 0.3679 < 0.8 with A = -1: min(-0.3679, -0.8) = -0.8 → loss 0.8
    let got = clipped_surrogate_loss(&[-1.0], &[0.0], &[-1.0], 0.2);
    assert!((got - 0.8).abs() < 1e-6, "{got}");
}

#[test]
fn value_loss_plain_and_clipped() {
    let (v, r, old) = ([1.0, 3.0], [0.0, 0.0], [0.0, 2.0]);
    assert!((value_loss(&v, &r, &old, None) - 5.0).abs() < 1e-6);
    // clipped values: [0 + clip(1) = 0.2, 2 + clip(1) = 2.2] → max(1, 0.04) = 1, max(9, 4.84) = 9
    assert!((value_loss(&v, &r, &old, Some(0.2)) - 5.0).abs() < 1e-6);
    // unclipped 0.25, clipped (-0.2 + 0.5)² = 0.09 → 0.25
    assert!((value_loss(&[-1.0], &[-0.5], &[0.0], Some(0.2)) - 0.25).abs() < 1e-6);
}

#[test]
fn kl_estimate_is_zero_for_equal_policies_and_positive_otherwise() {
    assert!(approx_kl(&[0.3, -0.2], &[0.3, -0.2]).abs() < 1e-12);
    let k = approx_kl(&[0.1], &[0.0]);
    assert!((k - (0.1f64.exp() - 1.0 - 0.1)).abs() < 1e-7);
}

#[test]
fn adaptive_lr_rule() {
    assert!((adapt_lr(3e-4, 0.05, 0.016, 1e-5, 1e-2) - 2e-4).abs() < 1e-12);
    assert!((adapt_lr(3e-4, 0.001, 0.016, 1e-5, 1e-2) - 4.5e-4).abs() < 1e-12);
    assert_eq!(adapt_lr(3e-4, 0.016, 0.016, 1e-5, 1e-2), 3e-4);
    assert_eq!(adapt_lr(1e-5, 1.0, 0.016, 1e-5, 1e-2), 1e-5);
    assert_eq!(adapt_lr(1e-2, 1e-4, 0.016, 1e-5, 1e-2), 1e-2);
}

#[test]
fn gradient_of_a_single_row_by_hand() {
    // μ = 0, σ = 1, a = 0.5: z = 0.5, log π = −0.125 − ln√(2π); old log π equal → r = 1, A = 2.
    let lp0 = -0.125 - HALF_LN_2PI;
    let inp = LossInputs {
        mean: &[0.0],
        log_std: &[0.0],
        actions: &[0.5],
        old_log_probs: &[lp0],
        advantages: &[2.0],
        values: &[1.0],
        old_values: &[1.0],
        returns: &[0.0],
    };
    let coefs = LossCoefs {
        clip_eps: 0.2,
        value_clip: None,
        value_coef: 0.5,
        entropy_coef: 0.01,
    };
    let (mut g, mut lp) = (LossGrads::default(), Vec::new());
    let s = ppo_loss(&inp, &coefs, &mut g, &mut lp);
    // ∂L/∂log π = −A r = −2; ∂log π/∂μ = z/σ = 0.5; ∂log π/∂log σ = z² − 1 = −0.75; ∂H/∂log σ = 1.
    assert!((g.d_mean[0] + 1.0).abs() < 1e-6);
    assert!((g.d_log_std[0] - (1.5 - 0.01)).abs() < 1e-6);
    // ∂(c_v (V − R)²)/∂V = 0.5 · 2 · 1
    assert!((g.d_values[0] - 1.0).abs() < 1e-6);
    assert!((s.policy_loss + 2.0).abs() < 1e-6 && (s.value_loss - 1.0).abs() < 1e-6);
    assert!(s.approx_kl.abs() < 1e-9 && s.clip_fraction == 0.0);
}

fn randn(n: usize, seed: u64, scale: f32) -> Vec<f32> {
    let mut rng = rng_for(seed, "oracle", 0);
    (0..n)
        .map(|_| {
            let x: f32 = StandardNormal.sample(&mut rng);
            scale * x
        })
        .collect::<Vec<f32>>()
}

/// A burn `Mlp` holding the dense MLP's weights (autodiff device).
fn burn_copy(net: &Network) -> Mlp {
    let Network::Mlp(net) = net else {
        panic!("the oracle is a plain MLP")
    };
    let dev = train_device();
    let s = net.sizes().to_vec();
    let mut m = Mlp::new(
        &s,
        net.activation(),
        1.0,
        1.0,
        &mut rng_for(0, "x", 0),
        &dev,
    );
    for (l, layer) in m.layers.iter_mut().enumerate() {
        let (w, b) = net.layer(l);
        layer.weight = Param::from_tensor(from_rows(w, s[l], s[l + 1], &dev).require_grad());
        layer.bias = Some(Param::from_tensor(vector(b, &dev).require_grad()));
    }
    m
}

/// The burn actor-critic the PPO used to train (the oracle).
#[derive(Module, Debug)]
struct BurnActorCritic {
    actor: Mlp,
    critic: Mlp,
    log_std: Param<Tensor<1>>,
}

fn grads_of(m: &Mlp, g: &GradientsParams) -> Vec<f32> {
    let mut out = Vec::new();
    for layer in &m.layers {
        out.extend(to_vec(g.get::<2>(layer.weight.id).expect("w grad")).expect("w"));
        let b = layer.bias.as_ref().expect("bias");
        out.extend(to_vec(g.get::<1>(b.id).expect("b grad")).expect("b"));
    }
    out
}

fn assert_close(name: &str, got: &[f32], want: &[f32]) {
    assert_eq!(got.len(), want.len(), "{name} length");
    let scale = want.iter().fold(0.0f32, |m, v| m.max(v.abs())).max(1e-6);
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-4 * scale + 1e-7,
            "{name}[{i}]: {g} vs {w} (scale {scale})"
        );
    }
}

/// The dense loss and all parameter gradients equal burn's autodiff of the same loss on the same weights.
#[test]
fn hand_written_gradient_matches_burn_autodiff() {
    for (value_clip, act) in [(None, Activation::Tanh), (Some(0.2), Activation::Elu)] {
        let cfg = PpoConfig {
            actor_hidden: vec![16, 16],
            critic_hidden: vec![16],
            activation: act,
            ..Default::default()
        };
        let (d, a, b) = (5, 3, 32);
        let mut model = ActorCritic::new(&cfg, d, a, &mut rng_for(3, "init", 0));
        model.log_std = vec![-0.3, 0.1, 0.4];
        let obs = randn(b * d, 1, 1.0);
        let actions = randn(b * a, 2, 1.0);
        let adv = randn(b, 4, 1.0);
        let returns = randn(b, 5, 1.0);
        // Old log-probs/values near the current ones, so some rows clip and some do not.
        let mut old_lp = Vec::new();
        let mean0 = model.actor.forward(&obs).to_vec();
        gaussian_log_probs(&mean0, &model.log_std, &actions, &mut old_lp);
        old_lp
            .iter_mut()
            .zip(randn(b, 6, 0.3))
            .for_each(|(o, n)| *o += n);
        let v0 = model.critic.forward(&obs).to_vec();
        let old_v: Vec<f32> = v0
            .iter()
            .zip(randn(b, 7, 0.3))
            .map(|(v, n)| v + n)
            .collect();
        let coefs = LossCoefs {
            clip_eps: 0.2,
            value_clip,
            value_coef: 0.5,
            entropy_coef: 0.01,
        };

        let mean = model.actor.forward_train(&obs).to_vec();
        let values = model.critic.forward_train(&obs).to_vec();
        let inp = LossInputs {
            mean: &mean,
            log_std: &model.log_std,
            actions: &actions,
            old_log_probs: &old_lp,
            advantages: &adv,
            values: &values,
            old_values: &old_v,
            returns: &returns,
        };
        let (mut g, mut lp) = (LossGrads::default(), Vec::new());
        let stats = ppo_loss(&inp, &coefs, &mut g, &mut lp);
        model.zero_grad();
        model.actor.backward(&g.d_mean, None);
        model.critic.backward(&g.d_values, None);

        // The same loss through burn, as the burn PPO computed it.
        let dev = train_device();
        let ac = BurnActorCritic {
            actor: burn_copy(&model.actor),
            critic: burn_copy(&model.critic),
            log_std: Param::from_tensor(vector(&model.log_std, &dev).require_grad()),
        };
        let (actor, critic, log_std) = (&ac.actor, &ac.critic, &ac.log_std);
        let ob = from_rows(&obs, b, d, &dev);
        let mu = actor.forward(ob.clone());
        let ls = log_std.val().reshape([1, a]);
        let z = (from_rows(&actions, b, a, &dev) - mu) / ls.clone().exp();
        let lpb: Tensor<1> = (z.square().mul_scalar(-0.5) - ls - HALF_LN_2PI)
            .sum_dim(1)
            .reshape([b]);
        let ratio = (lpb - vector(&old_lp, &dev)).exp();
        let advt = vector(&adv, &dev);
        let pl = (ratio.clone() * advt.clone())
            .min_pair(ratio.clamp(0.8, 1.2) * advt)
            .mean()
            .neg();
        let v: Tensor<1> = critic.forward(ob).reshape([b]);
        let (rt, ov) = (vector(&returns, &dev), vector(&old_v, &dev));
        let unclipped = (v.clone() - rt.clone()).square();
        let vl = match value_clip {
            None => unclipped.mean(),
            Some(eps) => unclipped
                .max_pair((ov.clone() + (v - ov).clamp(-eps, eps) - rt).square())
                .mean(),
        };
        let ent = log_std
            .val()
            .sum()
            .add_scalar(a as f32 * (0.5 + HALF_LN_2PI));
        let loss = pl + vl.mul_scalar(0.5) - ent.mul_scalar(0.01);
        let want_loss = loss.clone().into_scalar::<f32>();
        assert!(
            (stats.loss as f32 - want_loss).abs() < 1e-5 * want_loss.abs().max(1.0),
            "{} vs {want_loss}",
            stats.loss
        );
        let gp = GradientsParams::from_grads(loss.backward(), &ac);
        assert_close("actor", model.actor.grads(), &grads_of(actor, &gp));
        assert_close("critic", model.critic.grads(), &grads_of(critic, &gp));
        let gls = to_vec(gp.get::<1>(log_std.id).expect("log_std grad")).expect("ls");
        assert_close("log_std", &g.d_log_std, &gls);
        assert!(
            stats.clip_fraction > 0.0 && stats.clip_fraction < 1.0,
            "both branches exercised"
        );
    }
}

#[test]
fn bounds_loss_on_hand_computed_numbers() {
    // Bounds [-1, 1] and [0, 2]: soft bounds ±1.1 and [-0.1, 2.1].
    let (low, high) = ([-1.0, 0.0], [1.0, 2.0]);
    let mean = [1.5, 2.0, -1.3, -0.5];
    // Excess past the soft bounds: 0.4, 0 (inside), -0.2, -0.4; Σ² = 0.36 over 2 rows.
    let mut d = vec![1.0; 4];
    let loss = bounds_loss(&mean, &low, &high, 0.5, &mut d);
    assert!((loss - 0.5 * 0.36 / 2.0).abs() < 1e-7, "{loss}");
    // 2 · coef / rows · excess, added to what was there.
    let want = [1.2, 1.0, 0.9, 0.8];
    for (g, w) in d.iter().zip(want) {
        assert!((g - w).abs() < 1e-6, "{d:?}");
    }
    // Inside the soft bounds: no loss, no gradient.
    let mut d = vec![0.0; 4];
    assert_eq!(
        bounds_loss(&[1.05, 2.05, -1.05, -0.05], &low, &high, 0.5, &mut d),
        0.0
    );
    assert_eq!(d, vec![0.0; 4]);
}

#[test]
fn bounds_loss_gradient_matches_finite_differences() {
    let (low, high) = ([-1.0; 3], [1.0; 3]);
    let mean = [1.7f32, -0.3, -2.2, 0.9, 1.3, -1.4];
    let mut d = vec![0.0; 6];
    bounds_loss(&mean, &low, &high, 0.3, &mut d);
    let h = 1e-3f32;
    for i in 0..6 {
        let (mut up, mut down) = (mean, mean);
        up[i] += h;
        down[i] -= h;
        let mut scratch = vec![0.0; 6];
        let fd = (bounds_loss(&up, &low, &high, 0.3, &mut scratch)
            - bounds_loss(&down, &low, &high, 0.3, &mut scratch))
            / f64::from(2.0 * h);
        assert!(
            (fd as f32 - d[i]).abs() < 1e-4,
            "index {i}: {fd} vs {}",
            d[i]
        );
    }
}
