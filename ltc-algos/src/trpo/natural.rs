//! The pieces of TRPO's policy step as functions over plain slices (Schulman et al. 2015; as sb3-contrib's
//! `TRPO.train`): the surrogate objective and its gradient, the mean KL between diagonal Gaussians, the
//! Fisher-vector product of a Gaussian policy, conjugate gradient and the backtracking line search.

use ltc_core::{CoreError, CoreResult};

use crate::nn::dense::Network;

/// Σ xᵢ yᵢ in f64.
pub fn dot(x: &[f32], y: &[f32]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(&a, &b)| f64::from(a) * f64::from(b))
        .sum()
}

/// The surrogate objective mean(Aᵢ · exp(log π(aᵢ|sᵢ) − log π_old(aᵢ|sᵢ))).
pub fn surrogate(log_probs: &[f32], old_log_probs: &[f32], adv: &[f32]) -> f64 {
    let n = log_probs.len().max(1) as f64;
    let s: f64 = log_probs
        .iter()
        .zip(old_log_probs)
        .zip(adv)
        .map(|((&lp, &old), &a)| f64::from(a) * f64::from(lp - old).exp())
        .sum();
    s / n
}

/// ∂surrogate/∂μ (`rows × act_dim`) and ∂surrogate/∂log σ (`act_dim`) of a diagonal Gaussian policy with means
/// `mean` and log-std `log_std`, given the current `log_probs` of `actions`.
pub fn surrogate_grad(
    mean: &[f32],
    log_std: &[f32],
    actions: &[f32],
    log_probs: &[f32],
    old_log_probs: &[f32],
    adv: &[f32],
) -> (Vec<f32>, Vec<f32>) {
    let a = log_std.len();
    let inv_n = 1.0 / log_probs.len().max(1) as f32;
    let inv_std: Vec<f32> = log_std.iter().map(|s| (-s).exp()).collect();
    let mut d_mean = vec![0.0f32; mean.len()];
    let mut d_log_std = vec![0.0f64; a];
    for (i, (&lp, &old)) in log_probs.iter().zip(old_log_probs).enumerate() {
        // ∂/∂log πᵢ of Aᵢ · rᵢ / n.
        let g = adv[i] * (lp - old).exp() * inv_n;
        for j in 0..a {
            let z = (actions[i * a + j] - mean[i * a + j]) * inv_std[j];
            d_mean[i * a + j] = g * z * inv_std[j];
            d_log_std[j] += f64::from(g * (z * z - 1.0));
        }
    }
    (d_mean, d_log_std.iter().map(|&g| g as f32).collect())
}

/// The mean over rows of KL(N(μ_new, σ_new²) ‖ N(μ_old, σ_old²)) for diagonal Gaussians whose log σ is the same
/// for every row (the direction sb3-contrib measures).
pub fn mean_gaussian_kl(
    mean_new: &[f32],
    log_std_new: &[f32],
    mean_old: &[f32],
    log_std_old: &[f32],
) -> f64 {
    let a = log_std_new.len().max(1);
    let rows = (mean_new.len() / a).max(1) as f64;
    let var_old: Vec<f64> = log_std_old
        .iter()
        .map(|&s| (2.0 * f64::from(s)).exp())
        .collect();
    let per_row_const: f64 = log_std_new
        .iter()
        .zip(log_std_old)
        .zip(&var_old)
        .map(|((&ln, &lo), &vo)| {
            f64::from(lo - ln) + (2.0 * f64::from(ln)).exp() / (2.0 * vo) - 0.5
        })
        .sum();
    let sq: f64 = mean_new
        .iter()
        .zip(mean_old)
        .enumerate()
        .map(|(k, (&mn, &mo))| f64::from(mn - mo).powi(2) / (2.0 * var_old[k % a]))
        .sum();
    per_row_const + sq / rows
}

/// (F + damping · I) · v for the policy parameters `[actor params…, log σ…]`, where F is the Fisher information
/// of the mean-KL over the rows of the last `actor.forward_train` — the KL's Hessian at the current policy. For a
/// state-independent log σ it has no cross terms: Jᵀ diag(1/σ²) J / n on the mean network's parameters (J the
/// Jacobian of the means, by a Jacobian-vector product then a backward pass) and 2 on each log σ. Overwrites
/// `actor`'s gradients; `jv` is scratch.
pub fn fisher_vector_product(
    actor: &mut Network,
    log_std: &[f32],
    v: &[f32],
    damping: f32,
    jv: &mut Vec<f32>,
) -> CoreResult<Vec<f32>> {
    let p = actor.params().len();
    let a = log_std.len();
    if v.len() != p + a {
        return Err(CoreError::Shape(format!(
            "a vector of length {} for {} policy parameters",
            v.len(),
            p + a
        )));
    }
    actor.jvp(&v[..p], jv)?;
    let rows = (jv.len() / a.max(1)).max(1) as f32;
    let inv_var: Vec<f32> = log_std.iter().map(|s| (-2.0 * s).exp() / rows).collect();
    jv.chunks_exact_mut(a.max(1)).for_each(|row| {
        row.iter_mut().zip(&inv_var).for_each(|(x, &w)| *x *= w);
    });
    actor.zero_grad();
    actor.backward(jv, None);
    let mut out: Vec<f32> = actor
        .grads()
        .iter()
        .zip(&v[..p])
        .map(|(&g, &x)| g + damping * x)
        .collect();
    out.extend(v[p..].iter().map(|&x| (2.0 + damping) * x));
    Ok(out)
}

/// Solves A x = b by conjugate gradient from x = 0 with at most `max_iter` products `avp(p) = A p`, stopping
/// early once the squared residual is below `residual_tol` (sb3-contrib's `conjugate_gradient_solver`).
pub fn conjugate_gradient(
    mut avp: impl FnMut(&[f32]) -> CoreResult<Vec<f32>>,
    b: &[f32],
    max_iter: usize,
    residual_tol: f64,
) -> CoreResult<Vec<f32>> {
    let mut x = vec![0.0f32; b.len()];
    let mut r = b.to_vec();
    let mut p = b.to_vec();
    let mut rr = dot(&r, &r);
    for i in 0..max_iter {
        if rr < residual_tol {
            break;
        }
        let ap = avp(&p)?;
        let pap = dot(&p, &ap);
        if !(pap > 0.0 && pap.is_finite()) {
            return Err(CoreError::Agent(format!(
                "conjugate gradient: pᵀAp = {pap} at iteration {i}; the matrix is not positive definite"
            )));
        }
        let alpha = (rr / pap) as f32;
        x.iter_mut().zip(&p).for_each(|(x, &p)| *x += alpha * p);
        r.iter_mut().zip(&ap).for_each(|(r, &ap)| *r -= alpha * ap);
        let rr_new = dot(&r, &r);
        let beta = (rr_new / rr) as f32;
        p.iter_mut().zip(&r).for_each(|(p, &r)| *p = r + beta * *p);
        rr = rr_new;
    }
    Ok(x)
}

/// The outcome of [`backtracking_line_search`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearch {
    /// Whether a step was accepted (else the caller keeps the old policy).
    pub accepted: bool,
    /// The accepted fraction of the full step (0 when none was).
    pub coef: f32,
    /// Steps tried.
    pub tries: usize,
    /// Surrogate objective and KL of the accepted step (the old objective and 0 when none was).
    pub objective: f64,
    /// Mean KL of the accepted step.
    pub kl: f64,
}

/// Tries the fractions 1, s, s², … (s = `shrink`, at most `max_iter` of them) of the full natural-gradient step;
/// `eval(c)` moves the policy to θ_old + c · step and returns its (surrogate objective, mean KL). Accepts the first
/// fraction whose KL is below `max_kl` and whose objective exceeds `old_objective`.
pub fn backtracking_line_search(
    mut eval: impl FnMut(f32) -> CoreResult<(f64, f64)>,
    old_objective: f64,
    max_kl: f64,
    shrink: f32,
    max_iter: usize,
) -> CoreResult<LineSearch> {
    let mut coef = 1.0f32;
    for tries in 1..=max_iter {
        let (objective, kl) = eval(coef)?;
        if kl < max_kl && objective > old_objective {
            return Ok(LineSearch {
                accepted: true,
                coef,
                tries,
                objective,
                kl,
            });
        }
        coef *= shrink;
    }
    Ok(LineSearch {
        accepted: false,
        coef: 0.0,
        tries: max_iter,
        objective: old_objective,
        kl: 0.0,
    })
}
