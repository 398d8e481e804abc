//! One TRPO update, as sb3-contrib's `TRPO.train`: advantages through the estimator, the natural-gradient
//! direction by conjugate gradient on Fisher-vector products over the whole rollout, the largest step the KL bound
//! allows, a backtracking line search, then `n_critic_updates` passes of value regression with Adam.

use ltc_core::{CoreError, CoreResult, UpdateStats, minibatch_indices};

use super::TrpoConfig;
use super::natural::{
    backtracking_line_search, conjugate_gradient, dot, fisher_vector_product, mean_gaussian_kl,
    surrogate, surrogate_grad,
};
use crate::ppo::{PpoAgent, gather_into, gaussian_log_probs, normalize};

/// The policy step: returns (surrogate objective after the step, its KL, accepted, tries).
fn policy_step(
    agent: &mut PpoAgent,
    cfg: &TrpoConfig,
    adv: &[f32],
) -> CoreResult<(f64, f64, bool, usize)> {
    let (buf, model) = (&agent.buffer, &mut agent.model);
    let old_log_std = model.log_std.clone();
    let old_params = model.actor.params().to_vec();
    let old_mean = model.actor.forward_train(&buf.obs).to_vec();
    let mut lp = Vec::new();
    gaussian_log_probs(&old_mean, &old_log_std, &buf.actions, &mut lp);
    let objective = surrogate(&lp, &buf.log_probs, adv);
    let (d_mean, d_log_std) = surrogate_grad(
        &old_mean,
        &old_log_std,
        &buf.actions,
        &lp,
        &buf.log_probs,
        adv,
    );
    model.actor.zero_grad();
    model.actor.backward(&d_mean, None);
    let mut g = model.actor.grads().to_vec();
    g.extend_from_slice(&d_log_std);

    let mut jv = Vec::new();
    let mut fvp = |v: &[f32]| {
        fisher_vector_product(&mut model.actor, &old_log_std, v, cfg.cg_damping, &mut jv)
    };
    let dir = conjugate_gradient(&mut fvp, &g, cfg.cg_max_steps, 1e-10)?;
    let shs = dot(&dir, &fvp(&dir)?);
    if !(shs > 0.0 && shs.is_finite()) {
        return Err(CoreError::Agent(format!(
            "TRPO: the natural-gradient direction has sᵀFs = {shs}"
        )));
    }
    let max_step = (2.0 * f64::from(cfg.target_kl) / shs).sqrt() as f32;
    let p = old_params.len();
    let (mut params, mut log_std) = (old_params.clone(), old_log_std.clone());
    let ls = backtracking_line_search(
        |c| {
            let s = c * max_step;
            params
                .iter_mut()
                .zip(&old_params)
                .zip(&dir[..p])
                .for_each(|((x, &o), &d)| *x = o + s * d);
            log_std
                .iter_mut()
                .zip(&old_log_std)
                .zip(&dir[p..])
                .for_each(|((x, &o), &d)| *x = o + s * d);
            model.actor.set_params(&params)?;
            let mean = model.actor.forward(&buf.obs);
            gaussian_log_probs(mean, &log_std, &buf.actions, &mut lp);
            let kl = mean_gaussian_kl(mean, &log_std, &old_mean, &old_log_std);
            Ok((surrogate(&lp, &buf.log_probs, adv), kl))
        },
        objective,
        f64::from(cfg.target_kl),
        cfg.line_search_shrinking_factor,
        cfg.line_search_max_iter,
    )?;
    if ls.accepted {
        // The last evaluation was the accepted step: the actor already holds it.
        model.log_std = log_std;
    } else {
        model.actor.set_params(&old_params)?;
        model.log_std = old_log_std;
    }
    Ok((ls.objective, ls.kl, ls.accepted, ls.tries))
}

/// Value regression: `n_critic_updates` passes over the rollout in minibatches of about `batch_size`, MSE against
/// the estimator's returns, one Adam step each (actor and log σ get zero gradients, so Adam leaves them as they
/// are, as sb3-contrib drops their gradients). Returns the mean loss.
fn critic_regression(agent: &mut PpoAgent, cfg: &TrpoConfig, returns: &[f32]) -> CoreResult<f64> {
    let d = agent.buffer.obs_dim;
    let len = agent.buffer.len();
    let num_mb = len.div_ceil(cfg.batch_size);
    let (mut obs, mut ret, mut d_values) = (Vec::new(), Vec::new(), Vec::new());
    let (mut sum, mut n) = (0.0f64, 0.0f64);
    for _ in 0..cfg.n_critic_updates {
        for idx in minibatch_indices(len, num_mb, &mut agent.shuffle_rng) {
            gather_into(&mut obs, &agent.buffer.obs, d, &idx);
            gather_into(&mut ret, returns, 1, &idx);
            let model = &mut agent.model;
            let values = model.critic.forward_train(&obs);
            let inv_b = 1.0 / values.len().max(1) as f32;
            d_values.clear();
            d_values.extend(
                values
                    .iter()
                    .zip(&ret)
                    .map(|(&v, &r)| 2.0 * (v - r) * inv_b),
            );
            sum += values
                .iter()
                .zip(&ret)
                .map(|(&v, &r)| f64::from(v - r).powi(2))
                .sum::<f64>()
                * f64::from(inv_b);
            n += 1.0;
            model.zero_grad();
            model.critic.backward(&d_values, None);
            let (ap, ag) = model.actor.params_and_grads();
            let (cp, cg) = model.critic.params_and_grads();
            let (lp, lg) = (&mut model.log_std, &model.log_std_grad);
            agent
                .adam
                .step(agent.lr, &mut [(ap, &*ag), (cp, &*cg), (lp, lg)])?;
        }
    }
    Ok(sum / n.max(1.0))
}

/// One TRPO update of `agent` (the rollout in its buffer); the caller ends it with `finish_update`.
pub(crate) fn trpo_update(agent: &mut PpoAgent, cfg: &TrpoConfig) -> CoreResult<UpdateStats> {
    let est = agent
        .estimator
        .estimate(&agent.buffer.view(&agent.extras_view()))?;
    let mut adv = est.advantages;
    if cfg.normalize_advantages {
        normalize(&mut adv);
    }
    let (objective, kl, accepted, tries) = policy_step(agent, cfg, &adv)?;
    let value_loss = critic_regression(agent, cfg, &est.returns)?;
    let log_std = &agent.model.log_std;
    let std = log_std.iter().map(|s| f64::from(s.exp())).sum::<f64>() / log_std.len().max(1) as f64;
    Ok(vec![
        ("policy_objective", objective),
        ("kl_divergence", kl),
        ("line_search_success", f64::from(u8::from(accepted))),
        ("line_search_tries", tries as f64),
        ("value_loss", value_loss),
        ("std", std),
    ])
}
