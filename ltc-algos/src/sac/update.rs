//! One SAC update: `gradient_steps` steps, each in Stable-Baselines3's order — sample a batch; the temperature step
//! (loss `−log α · (log π(ã|s) + H̄)`); the soft Bellman targets from the target critics; the twin-critic step; the
//! actor step through the updated critics (`min(Q1, Q2)` at the reparameterised actions); the polyak target update.
//! α is read before its own step, as SB3 does.

use ltc_core::{CoreResult, ReplaySample, UpdateStats};

use super::SacAgent;
use super::loss::{actor_output_grads, critic_loss, soft_targets, squashed_actions};
use crate::offpolicy::{concat_rows, polyak_update};

#[derive(Default)]
struct Sums {
    actor: f64,
    critic: f64,
    alpha_loss: f64,
    q: f64,
    log_prob: f64,
}

pub(super) fn sac_update(agent: &mut SacAgent) -> CoreResult<UpdateStats> {
    let mut sums = Sums::default();
    let steps = agent.cfg.gradient_steps;
    for _ in 0..steps {
        gradient_step(agent, &mut sums)?;
    }
    let n = steps.max(1) as f64;
    Ok(vec![
        ("actor_loss", sums.actor / n),
        ("critic_loss", sums.critic / n),
        ("ent_coef", f64::from(agent.alpha())),
        ("ent_coef_loss", sums.alpha_loss / n),
        ("q_mean", sums.q / n),
        ("log_prob_mean", sums.log_prob / n),
    ])
}

fn gradient_step(ag: &mut SacAgent, sums: &mut Sums) -> CoreResult<()> {
    let (a, bsz) = (ag.act_dim, ag.cfg.batch_size);
    let batch = ag.replay.sample(bsz, &mut ag.sample_rng)?;
    // The actor's reparameterised actions at s (its activations stay for the actor's backward pass).
    let out = ag.actor.forward_train(&batch.obs).to_vec();
    let eps = SacAgent::normal(&mut ag.noise_rng, bsz * a);
    let (a_pi, logp_pi) = squashed_actions(&out, &eps, a);
    let mean_logp = logp_pi.iter().map(|&x| f64::from(x)).sum::<f64>() / bsz as f64;
    let alpha = ag.alpha();
    if ag.cfg.auto_entropy {
        sums.alpha_loss += temperature_step(ag, mean_logp)?;
    }
    let y = bellman_targets(ag, &batch, alpha);
    critic_step(ag, &batch, &y, sums)?;
    let pi = Reparameterised {
        out: &out,
        eps: &eps,
        actions: &a_pi,
        log_probs: &logp_pi,
    };
    sums.actor += actor_step(ag, &batch, &pi, alpha)?;
    // The critics' gradients from the actor's pass are not used (zeroed before their next step).
    ag.critics.iter_mut().for_each(|c| c.zero_grad());
    ag.gradient_steps += 1;
    if ag
        .gradient_steps
        .is_multiple_of(ag.cfg.target_update_interval as u64)
    {
        for k in 0..2 {
            let src = ag.critics[k].params().to_vec();
            polyak_update(ag.targets[k].params_mut(), &src, ag.cfg.tau);
        }
    }
    sums.log_prob += mean_logp;
    Ok(())
}

/// The actor's output at the batch's states and the squashed actions drawn from it.
struct Reparameterised<'a> {
    out: &'a [f32],
    eps: &'a [f32],
    actions: &'a [f32],
    log_probs: &'a [f32],
}

/// One Adam step on log α; returns the temperature loss `−log α · (log π + H̄)` (before the step).
fn temperature_step(ag: &mut SacAgent, mean_logp: f64) -> CoreResult<f64> {
    let grad = -(mean_logp as f32 + ag.target_entropy);
    let loss = -f64::from(ag.log_alpha[0]) * (mean_logp + f64::from(ag.target_entropy));
    let g = [grad];
    ag.alpha_adam.step(
        ag.cfg.learning_rate,
        &mut [(ag.log_alpha.as_mut_slice(), g.as_slice())],
    )?;
    Ok(loss)
}

/// Soft Bellman targets from the target critics at fresh actions of the current actor at s'.
fn bellman_targets(ag: &mut SacAgent, batch: &ReplaySample, alpha: f32) -> Vec<f32> {
    let (d, a, bsz) = (ag.obs_dim, ag.act_dim, ag.cfg.batch_size);
    let out_next = ag.actor.forward(&batch.next_obs).to_vec();
    let eps_next = SacAgent::normal(&mut ag.noise_rng, bsz * a);
    let (a_next, logp_next) = squashed_actions(&out_next, &eps_next, a);
    let x_next = concat_rows(&batch.next_obs, &a_next, d, a);
    let q1n = ag.targets[0].forward(&x_next).to_vec();
    let q2n = ag.targets[1].forward(&x_next).to_vec();
    soft_targets(
        &batch.rewards,
        &batch.terminated,
        &q1n,
        &q2n,
        &logp_next,
        ag.cfg.gamma,
        alpha,
    )
}

/// The twin critics' regression on `y`, one Adam step over both.
fn critic_step(
    ag: &mut SacAgent,
    batch: &ReplaySample,
    y: &[f32],
    sums: &mut Sums,
) -> CoreResult<()> {
    let (d, a, bsz) = (ag.obs_dim, ag.act_dim, ag.cfg.batch_size);
    let x = concat_rows(&batch.obs, &batch.actions, d, a);
    let mut grad = Vec::new();
    for k in 0..2 {
        let q = ag.critics[k].forward_train(&x).to_vec();
        sums.critic += critic_loss(&q, y, &mut grad);
        sums.q += q.iter().map(|&v| f64::from(v)).sum::<f64>() / (2 * bsz) as f64;
        ag.critics[k].zero_grad();
        ag.critics[k].backward(&grad, None);
    }
    let [c0, c1] = &mut ag.critics;
    let (p0, g0) = c0.params_and_grads();
    let (p1, g1) = c1.params_and_grads();
    ag.critic_adam
        .step(ag.cfg.learning_rate, &mut [(p0, &*g0), (p1, &*g1)])
}

/// The actor's step: ∂/∂a of min(Q1, Q2) at the reparameterised actions, through the updated critics; returns
/// the actor loss `E[α log π − min Q]`.
fn actor_step(
    ag: &mut SacAgent,
    batch: &ReplaySample,
    pi: &Reparameterised<'_>,
    alpha: f32,
) -> CoreResult<f64> {
    let (d, a, bsz) = (ag.obs_dim, ag.act_dim, ag.cfg.batch_size);
    let x_pi = concat_rows(&batch.obs, pi.actions, d, a);
    let q_pi: Vec<Vec<f32>> = (0..2)
        .map(|k| ag.critics[k].forward_train(&x_pi).to_vec())
        .collect();
    let mut dq_da = vec![0.0f32; bsz * a];
    let mut d_input = Vec::new();
    for k in 0..2 {
        // d(min)/dQ_k is 1 where Q_k is the smaller one (ties go to Q1).
        let pick: Vec<f32> = (0..bsz)
            .map(|b| {
                let first = q_pi[0][b] <= q_pi[1][b];
                if (k == 0) == first { 1.0 } else { 0.0 }
            })
            .collect();
        ag.critics[k].backward(&pick, Some(&mut d_input));
        for b in 0..bsz {
            for i in 0..a {
                dq_da[b * a + i] += d_input[b * (d + a) + d + i];
            }
        }
    }
    let actor_loss = (q_pi[0].iter().zip(&q_pi[1]))
        .zip(pi.log_probs)
        .fold(0.0f64, |acc, ((&q1, &q2), &logp)| {
            acc + f64::from(alpha * logp - q1.min(q2)) / bsz as f64
        });
    let grads = actor_output_grads(pi.out, pi.eps, &dq_da, alpha, a);
    ag.actor.zero_grad();
    ag.actor.backward(&grads, None);
    let (p, g) = ag.actor.params_and_grads();
    ag.actor_adam.step(ag.cfg.learning_rate, &mut [(p, &*g)])?;
    Ok(actor_loss)
}
