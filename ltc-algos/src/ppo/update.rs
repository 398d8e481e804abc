//! One PPO update: advantages, then `num_epochs` passes of `num_minibatches` clipped-surrogate steps.

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::Tensor;

use ltc_core::{CoreError, CoreResult, EstimatorParams, UpdateStats, minibatch_indices};

use super::PpoAgent;
use super::config::LrSchedule;
use super::loss::{adapt_lr, approx_kl, clipped_surrogate_loss, value_loss};
use crate::nn::{clip_grad_norm, from_rows, vector};

/// Rows `idx` of a row-major matrix with `width` columns.
fn gather(data: &[f32], width: usize, idx: &[usize]) -> Vec<f32> {
    let mut out = Vec::with_capacity(idx.len() * width);
    for &i in idx {
        out.extend_from_slice(&data[i * width..(i + 1) * width]);
    }
    out
}

fn scalar(t: Tensor<1>) -> f64 {
    f64::from(t.into_scalar::<f32>())
}

/// Mean and standard deviation normalisation in place.
pub(crate) fn normalize(x: &mut [f32]) {
    let n = x.len().max(1) as f64;
    let mean = x.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = x
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    let std = var.sqrt() + 1e-8;
    x.iter_mut()
        .for_each(|v| *v = ((f64::from(*v) - mean) / std) as f32);
}

/// Estimator parameters of this PPO configuration.
pub(crate) fn estimator_params(cfg: &super::PpoConfig) -> EstimatorParams {
    EstimatorParams {
        gamma: cfg.gamma,
        gae_lambda: cfg.gae_lambda,
        coefficients: Vec::new(),
    }
}

#[derive(Default)]
struct Sums {
    policy: f64,
    value: f64,
    kl: f64,
    clip_frac: f64,
    grad_norm: f64,
    n: f64,
}

pub(crate) fn ppo_update(agent: &mut PpoAgent) -> CoreResult<UpdateStats> {
    let cfg = agent.cfg.clone();
    let buf = &agent.buffer;
    let est = agent.estimator.estimate(&buf.view(&[]))?;
    let mut adv = est.advantages;
    if cfg.normalize_advantages {
        normalize(&mut adv);
    }
    let (d, a, len) = (agent.obs_dim, agent.act_dim, buf.len());
    let dev = agent.train_dev.clone();
    let mut model = agent
        .model
        .take()
        .ok_or_else(|| CoreError::Agent("model missing".into()))?;
    let mut sums = Sums::default();
    for _ in 0..cfg.num_epochs {
        for idx in minibatch_indices(len, cfg.num_minibatches, &mut agent.shuffle_rng) {
            let b = idx.len();
            let obs = from_rows(&gather(&buf.obs, d, &idx), b, d, &dev);
            let act = from_rows(&gather(&buf.actions, a, &idx), b, a, &dev);
            let old_lp = vector(&gather(&buf.log_probs, 1, &idx), &dev);
            let old_v = vector(&gather(&buf.values, 1, &idx), &dev);
            let ret = vector(&gather(&est.returns, 1, &idx), &dev);
            let adv_t = vector(&gather(&adv, 1, &idx), &dev);

            let mean = model.actor.forward(obs.clone());
            let lp = model.log_prob(mean, act);
            let pl = clipped_surrogate_loss(lp.clone(), old_lp.clone(), adv_t, cfg.clip_eps);
            let vl = value_loss(
                model.value(obs),
                ret,
                old_v,
                cfg.clip_value_loss.then_some(cfg.clip_eps),
            );
            let ent = model.entropy();
            let loss = pl.clone() + vl.clone().mul_scalar(cfg.value_loss_coef)
                - ent.mul_scalar(cfg.entropy_coef);

            let ratio_dev = (lp.clone() - old_lp.clone()).exp().sub_scalar(1.0).abs();
            let clip_frac = scalar(ratio_dev.greater_elem(cfg.clip_eps).float().mean());
            let kl = scalar(approx_kl(lp.detach(), old_lp));
            if cfg.lr_schedule == LrSchedule::Adaptive {
                agent.lr = adapt_lr(agent.lr, kl, cfg.desired_kl, cfg.lr_min, cfg.lr_max);
            }
            let mut grads = GradientsParams::from_grads(loss.backward(), &model);
            sums.grad_norm += f64::from(clip_grad_norm(&model, &mut grads, cfg.max_grad_norm));
            model = agent.optim.step(agent.lr, model, grads);
            sums.policy += scalar(pl);
            sums.value += scalar(vl);
            sums.kl += kl;
            sums.clip_frac += clip_frac;
            sums.n += 1.0;
        }
    }
    agent.infer = model.valid();
    let entropy = scalar(model.entropy());
    agent.model = Some(model);
    let n = sums.n.max(1.0);
    Ok(vec![
        ("policy_loss", sums.policy / n),
        ("value_loss", sums.value / n),
        ("entropy", entropy),
        ("approx_kl", sums.kl / n),
        ("clip_fraction", sums.clip_frac / n),
        ("grad_norm", sums.grad_norm / n),
        ("lr", agent.lr),
    ])
}
