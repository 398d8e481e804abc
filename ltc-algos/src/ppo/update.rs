//! One PPO update: advantages, then `num_epochs` passes of `num_minibatches` clipped-surrogate steps, each a dense
//! forward, the hand-written loss gradient ([`super::loss::ppo_loss`]), a backward pass, global norm clipping and
//! one Adam step over actor, critic and log σ together. With `normalization`, the old log-probabilities and values
//! are first recomputed in training mode, minibatch by minibatch (see [`super`]).

use ltc_core::{CoreResult, EstimatorParams, RolloutBuffer, UpdateStats, minibatch_indices};

use super::config::LrSchedule;
use super::loss::{LossCoefs, LossGrads, LossInputs, adapt_lr, bounds_loss, ppo_loss};
use super::{ActorCritic, PpoAgent};
use crate::nn::dense::{Adam, clip_grad_norm};

/// Rows `idx` of a row-major matrix with `width` columns, into `out`.
pub(crate) fn gather_into(out: &mut Vec<f32>, data: &[f32], width: usize, idx: &[usize]) {
    out.clear();
    for &i in idx {
        out.extend_from_slice(&data[i * width..(i + 1) * width]);
    }
}

/// Mean and (population) standard deviation, in f64.
pub(crate) fn mean_std(x: &[f32]) -> (f64, f64) {
    let n = x.len().max(1) as f64;
    let mean = x.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = x
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    (mean, var.sqrt())
}

/// Mean and standard deviation normalisation in place.
pub(crate) fn normalize(x: &mut [f32]) {
    let (mean, std) = mean_std(x);
    let std = std + 1e-8;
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

/// Gathered minibatch rows, reused across minibatches.
#[derive(Default)]
struct Batch {
    obs: Vec<f32>,
    actions: Vec<f32>,
    old_log_probs: Vec<f32>,
    old_values: Vec<f32>,
    returns: Vec<f32>,
    advantages: Vec<f32>,
    log_probs: Vec<f32>,
}

/// log π_old(a|s) and V_old(s) of every minibatch of `plan` (epochs × minibatches × rows) in training mode, with
/// the weights before the update's first step (BatchNorm with each minibatch's own statistics; see [`super`]).
fn batch_stat_old_outputs(
    model: &mut ActorCritic,
    buf: &RolloutBuffer,
    (d, a): (usize, usize),
    plan: &[Vec<Vec<usize>>],
) -> Vec<Vec<(Vec<f32>, Vec<f32>)>> {
    let (mut obs, mut actions) = (Vec::new(), Vec::new());
    plan.iter()
        .map(|epoch| {
            epoch
                .iter()
                .map(|idx| {
                    gather_into(&mut obs, &buf.obs, d, idx);
                    gather_into(&mut actions, &buf.actions, a, idx);
                    let (mut lp, mut v) = (Vec::new(), Vec::new());
                    model.batch_stat_outputs(&obs, &actions, &mut lp, &mut v);
                    (lp, v)
                })
                .collect()
        })
        .collect()
}

/// Backward passes from the loss gradients, global norm clipping and one Adam step over actor, critic and log σ;
/// returns the gradient norm before clipping.
fn apply_grads(
    model: &mut ActorCritic,
    adam: &mut Adam,
    lr: f64,
    grads: &LossGrads,
    max_grad_norm: f32,
) -> CoreResult<f32> {
    model.zero_grad();
    model.actor.backward(&grads.d_mean, None);
    model.critic.backward(&grads.d_values, None);
    model.log_std_grad.copy_from_slice(&grads.d_log_std);
    let (ap, ag) = model.actor.params_and_grads();
    let (cp, cg) = model.critic.params_and_grads();
    let (lp, lg) = (&mut model.log_std, &mut model.log_std_grad);
    let norm = clip_grad_norm(&mut [&mut *ag, &mut *cg, &mut *lg], max_grad_norm);
    adam.step(lr, &mut [(ap, &*ag), (cp, &*cg), (lp, &*lg)])?;
    Ok(norm)
}

pub(crate) fn ppo_update(agent: &mut PpoAgent) -> CoreResult<UpdateStats> {
    let cfg = agent.cfg.clone();
    let buf = &agent.buffer;
    let extras = agent.extras_view();
    let est = agent.estimator.estimate(&buf.view(&extras))?;
    let mut adv = est.advantages;
    if cfg.normalize_advantages {
        normalize(&mut adv);
    }
    let (d, a, len) = (agent.obs_dim, agent.act_dim, buf.len());
    let coefs = LossCoefs {
        clip_eps: cfg.clip_eps,
        value_clip: cfg.clip_value_loss.then_some(cfg.clip_eps),
        value_coef: cfg.value_loss_coef,
        entropy_coef: cfg.entropy_coef,
    };
    let model = &mut agent.model;
    let plan: Vec<Vec<Vec<usize>>> = (0..cfg.num_epochs)
        .map(|_| minibatch_indices(len, cfg.num_minibatches, &mut agent.shuffle_rng))
        .collect();
    let old = model
        .is_normalized()
        .then(|| batch_stat_old_outputs(model, buf, (d, a), &plan));
    let (mut mb, mut grads, mut sums) = (Batch::default(), LossGrads::default(), Sums::default());
    for (e, epoch) in plan.iter().enumerate() {
        for (k, idx) in epoch.iter().enumerate() {
            gather_into(&mut mb.obs, &buf.obs, d, idx);
            gather_into(&mut mb.actions, &buf.actions, a, idx);
            if let Some(old) = &old {
                (mb.old_log_probs, mb.old_values) = old[e][k].clone();
            } else {
                gather_into(&mut mb.old_log_probs, &buf.log_probs, 1, idx);
                gather_into(&mut mb.old_values, &buf.values, 1, idx);
            }
            gather_into(&mut mb.returns, &est.returns, 1, idx);
            gather_into(&mut mb.advantages, &adv, 1, idx);

            let mean = model.actor.forward_train(&mb.obs);
            let values = model.critic.forward_train(&mb.obs);
            let inputs = LossInputs {
                mean,
                log_std: &model.log_std,
                actions: &mb.actions,
                old_log_probs: &mb.old_log_probs,
                advantages: &mb.advantages,
                values,
                old_values: &mb.old_values,
                returns: &mb.returns,
            };
            let stats = ppo_loss(&inputs, &coefs, &mut grads, &mut mb.log_probs);
            if cfg.bounds_loss_coef > 0.0 {
                let (low, high) = (&agent.act_low, &agent.act_high);
                bounds_loss(mean, low, high, cfg.bounds_loss_coef, &mut grads.d_mean);
            }
            if cfg.lr_schedule == LrSchedule::Adaptive {
                agent.lr = adapt_lr(
                    agent.lr,
                    stats.approx_kl,
                    cfg.desired_kl,
                    cfg.lr_min,
                    cfg.lr_max,
                );
            }
            let norm = apply_grads(model, &mut agent.adam, agent.lr, &grads, cfg.max_grad_norm)?;
            sums.grad_norm += f64::from(norm);
            sums.policy += stats.policy_loss;
            sums.value += stats.value_loss;
            sums.kl += stats.approx_kl;
            sums.clip_frac += stats.clip_fraction;
            sums.n += 1.0;
        }
    }
    let n = sums.n.max(1.0);
    Ok(vec![
        ("policy_loss", sums.policy / n),
        ("value_loss", sums.value / n),
        ("entropy", f64::from(model.entropy())),
        ("approx_kl", sums.kl / n),
        ("clip_fraction", sums.clip_frac / n),
        ("grad_norm", sums.grad_norm / n),
        ("lr", agent.lr),
    ])
}
