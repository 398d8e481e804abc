//! LTC's advantage terms (paper §5.2) as pure functions, and the estimators that combine them.
//!
//! - Lyapunov stability advantage (Eq. 9): `A_L = min(k · V_L(s_t)^α, −L_f V_L(s_t))`, with the Lie derivative
//!   approximated by the finite difference `L_f V_L(s_t) = (V_L(s_{t+1}) − V_L(s_t)) / Δt` (Eq. 8).
//! - Intrinsic advantage (Eq. 6): `A_I = min(k_I · (V(s_{t+1}) − V(s_t)), 0)`, with `V(s_{t+1}) = 0` where the
//!   episode terminated (a terminal state has no value) and the value of the true final observation where it was
//!   truncated.
//! - Hybrid advantage (Eq. 10–11): `A_all = β1 · A_GAE + β2 · A_L + β3 · A_I`, `β1 + β2 + β3 = 1`; the value target
//!   stays the GAE return.
//!
//! `V_L^α` is taken of `max(V_L, 0)`: a Lyapunov candidate is non-negative by construction of its risk (the first
//! term penalises negative values), but a network can still output a negative value, for which a real power with
//! α = 0.7 is undefined. Our choice: such a state gets `k · 0 = 0` as its upper clip.

use serde::{Deserialize, Serialize};

use crate::ppo::mean_std;

use ltc_core::{
    AdvantageEstimator, Advantages, CoreError, CoreResult, EstimatorEntry, EstimatorParams,
    RolloutView, gae,
};

/// Name of the extra signal holding `V_L(s_t)` in a [`RolloutView`].
pub const EXTRA_LYAPUNOV: &str = "lyapunov";
/// Name of the extra signal holding `V_L(s_{t+1})` (of the true next observation) in a [`RolloutView`].
pub const EXTRA_LYAPUNOV_NEXT: &str = "lyapunov_next";

/// The linear schedule of the Lyapunov coefficient `k` (appendix: "increase k linearly from 0.1 to 1 according to
/// the training steps"): `k_start` at `progress = 0`, `k_end` at `progress = 1`, clamped outside.
pub fn lyapunov_k(progress: f64, k_start: f32, k_end: f32) -> f32 {
    let p = progress.clamp(0.0, 1.0) as f32;
    k_start + (k_end - k_start) * p
}

/// Finite-difference Lie derivative (Eq. 8): `(V_L(s_{t+1}) − V_L(s_t)) / Δt`.
pub fn lie_derivative(v_l: f32, v_l_next: f32, dt: f32) -> f32 {
    (v_l_next - v_l) / dt
}

/// Lyapunov stability advantage of one transition (Eq. 9): `min(k · max(V_L, 0)^α, −L_f V_L)`.
pub fn lyapunov_advantage(v_l: f32, v_l_next: f32, dt: f32, k: f32, alpha: f32) -> f32 {
    let bound = k * v_l.max(0.0).powf(alpha);
    bound.min(-lie_derivative(v_l, v_l_next, dt))
}

/// Intrinsic advantage of one transition (Eq. 6): `min(k_I · (V(s_{t+1}) − V(s_t)), 0)`, `V(s_{t+1}) = 0` when
/// `terminated`.
pub fn intrinsic_advantage(value: f32, next_value: f32, terminated: bool, k_i: f32) -> f32 {
    let next = if terminated { 0.0 } else { next_value };
    (k_i * (next - value)).min(0.0)
}

/// Checks LTC's mixing weights: each in `[0, 1]` and `β1 + β2 + β3 = 1` (to 1e-5). The error names the keys
/// under `prefix` (for example `algo.ltc`) and their values.
pub fn check_betas(prefix: &str, betas: [f32; 3]) -> Result<(), String> {
    let [b1, b2, b3] = betas;
    let listing = format!("{prefix}.beta1 = {b1}, {prefix}.beta2 = {b2}, {prefix}.beta3 = {b3}");
    if betas.iter().any(|b| !(0.0..=1.0).contains(b)) {
        return Err(format!("{listing}: each must lie in [0, 1]"));
    }
    let sum = b1 + b2 + b3;
    if (sum - 1.0).abs() > 1e-5 {
        return Err(format!("{listing}: they must sum to 1 (they sum to {sum})"));
    }
    Ok(())
}

fn extra<'a>(view: &RolloutView<'a>, name: &str) -> CoreResult<&'a [f32]> {
    let v = view.extra(name).ok_or_else(|| {
        CoreError::Shape(format!(
            "the rollout has no `{name}` signal (the Lyapunov advantage needs the agent's Lyapunov critic)"
        ))
    })?;
    if v.len() != view.rewards.len() {
        return Err(CoreError::Shape(format!(
            "`{name}` has {} values for {} transitions",
            v.len(),
            view.rewards.len()
        )));
    }
    Ok(v)
}

/// `A_L` of every transition of `view`, from its `lyapunov` and `lyapunov_next` extras.
pub fn lyapunov_advantages(
    view: &RolloutView<'_>,
    dt: f32,
    k: f32,
    alpha: f32,
) -> CoreResult<Vec<f32>> {
    let v = extra(view, EXTRA_LYAPUNOV)?;
    let next = extra(view, EXTRA_LYAPUNOV_NEXT)?;
    Ok(v.iter()
        .zip(next)
        .map(|(&a, &b)| lyapunov_advantage(a, b, dt, k, alpha))
        .collect())
}

/// `A_I` of every transition of `view`, from its values and next values.
pub fn intrinsic_advantages(view: &RolloutView<'_>, k_i: f32) -> CoreResult<Vec<f32>> {
    if view.values.len() != view.rewards.len() || view.next_values.len() != view.rewards.len() {
        return Err(CoreError::Shape(
            "values and next values must match the rewards".into(),
        ));
    }
    Ok((0..view.rewards.len())
        .map(|i| intrinsic_advantage(view.values[i], view.next_values[i], view.terminated[i], k_i))
        .collect())
}

/// How A_L and A_I enter the hybrid mix (`algo.ltc.part_scale`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartScale {
    /// Eq. 10 as written: `β1 · A_GAE + β2 · A_L + β3 · A_I` of the raw terms (the default).
    #[default]
    Raw,
    /// Our variant: A_L and A_I are each rescaled to A_GAE's standard deviation over the rollout before the mix, so
    /// the β weigh the parts' spreads (a part with no spread is left as it is).
    GaeStd,
}

impl PartScale {
    /// The estimator coefficient that carries it (`part_scale`: 0 raw, 1 gae_std).
    pub fn coefficient(self) -> f32 {
        match self {
            Self::Raw => 0.0,
            Self::GaeStd => 1.0,
        }
    }

    fn from_coefficient(c: f32) -> CoreResult<Self> {
        match c {
            0.0 => Ok(Self::Raw),
            1.0 => Ok(Self::GaeStd),
            _ => Err(CoreError::Agent(format!(
                "coefficient `part_scale` = {c}: allowed 0 (raw) or 1 (gae_std)"
            ))),
        }
    }
}

/// Everything the LTC estimators are built from.
#[derive(Debug, Clone, PartialEq)]
pub struct LtcAdvantageParams {
    /// Discount factor γ (GAE).
    pub gamma: f32,
    /// GAE's λ.
    pub gae_lambda: f32,
    /// β1, β2, β3: weights of `A_GAE`, `A_L`, `A_I`.
    pub betas: [f32; 3],
    /// The env's control period Δt in seconds (the Lie derivative's step).
    pub dt: f32,
    /// The current Lyapunov coefficient k (from [`lyapunov_k`]).
    pub k: f32,
    /// The exponent α of `V_L^α` (paper: 0.7).
    pub alpha: f32,
    /// The intrinsic advantage's k_I.
    pub intrinsic_k: f32,
    /// How A_L and A_I are scaled before the mix.
    pub part_scale: PartScale,
}

/// Which of LTC's advantage terms an estimator returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LtcTerm {
    /// `A_L` alone (returns: the GAE returns).
    Lyapunov,
    /// `A_I` alone (returns: the GAE returns).
    Intrinsic,
    /// `β1 · A_GAE + β2 · A_L + β3 · A_I`.
    Hybrid,
}

/// An LTC advantage estimator: one of [`LtcTerm`] with its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct LtcEstimator {
    /// The term it computes.
    pub term: LtcTerm,
    /// Its parameters.
    pub params: LtcAdvantageParams,
}

impl AdvantageEstimator for LtcEstimator {
    fn name(&self) -> &str {
        match self.term {
            LtcTerm::Lyapunov => "lyapunov",
            LtcTerm::Intrinsic => "intrinsic",
            LtcTerm::Hybrid => "hybrid",
        }
    }

    fn estimate(&self, view: &RolloutView<'_>) -> CoreResult<Advantages> {
        let p = &self.params;
        let base = gae(view, p.gamma, p.gae_lambda)?;
        let advantages = match self.term {
            LtcTerm::Lyapunov => lyapunov_advantages(view, p.dt, p.k, p.alpha)?,
            LtcTerm::Intrinsic => intrinsic_advantages(view, p.intrinsic_k)?,
            LtcTerm::Hybrid => {
                let (a_l, a_i) = parts(view, p)?;
                mix(&base.advantages, a_l.as_deref(), a_i.as_deref(), p)
            }
        };
        Ok(Advantages {
            advantages,
            returns: base.returns,
        })
    }
}

/// A_L and A_I of a rollout, each `None` where its weight is zero.
type Parts = (Option<Vec<f32>>, Option<Vec<f32>>);

/// A_L and A_I of `view`, each only where its weight is not zero (so PPO + one part does not need the other part's
/// signals).
fn parts(view: &RolloutView<'_>, p: &LtcAdvantageParams) -> CoreResult<Parts> {
    let a_l = (p.betas[1] != 0.0)
        .then(|| lyapunov_advantages(view, p.dt, p.k, p.alpha))
        .transpose()?;
    let a_i = (p.betas[2] != 0.0)
        .then(|| intrinsic_advantages(view, p.intrinsic_k))
        .transpose()?;
    Ok((a_l, a_i))
}

/// `β1 · A_GAE + β2 · A_L + β3 · A_I` (an absent part counts as zero), A_L and A_I first rescaled per
/// `p.part_scale`.
fn mix(gae: &[f32], a_l: Option<&[f32]>, a_i: Option<&[f32]>, p: &LtcAdvantageParams) -> Vec<f32> {
    let gae_std = mean_std(gae).1;
    let scale = |part: &[f32]| -> f32 {
        let s = mean_std(part).1;
        match p.part_scale {
            PartScale::GaeStd if s > 0.0 => (gae_std / s) as f32,
            _ => 1.0,
        }
    };
    let [b1, b2, b3] = p.betas;
    let mut out: Vec<f32> = gae.iter().map(|&g| b1 * g).collect();
    for (part, beta) in [(a_l, b2), (a_i, b3)] {
        if let Some(part) = part {
            let w = beta * scale(part);
            out.iter_mut().zip(part).for_each(|(o, &a)| *o += w * a);
        }
    }
    out
}

/// Pearson correlation of `a` and `b` (0 where either has no spread).
fn correlation(a: &[f32], b: &[f32]) -> f64 {
    let ((ma, sa), (mb, sb)) = (mean_std(a), mean_std(b));
    if sa == 0.0 || sb == 0.0 {
        return 0.0;
    }
    let n = a.len().max(1) as f64;
    let cov = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (f64::from(x) - ma) * (f64::from(y) - mb))
        .sum::<f64>()
        / n;
    cov / (sa * sb)
}

/// Diagnostics of one rollout's advantage parts, as update statistics: `adv_gae_std`, then `adv_lyapunov_mean` and
/// `adv_lyapunov_std` where β2 ≠ 0, `adv_intrinsic_mean` and `adv_intrinsic_std` where β3 ≠ 0 (the raw terms,
/// before any `part_scale`), and `adv_mix_gae_corr`, the correlation of the hybrid mix with A_GAE (1: the mix is
/// A_GAE's ranking; near 0: the other parts decide it).
pub fn part_stats(
    view: &RolloutView<'_>,
    p: &LtcAdvantageParams,
) -> CoreResult<Vec<(&'static str, f64)>> {
    let base = gae(view, p.gamma, p.gae_lambda)?;
    let (a_l, a_i) = parts(view, p)?;
    let mut stats = vec![("adv_gae_std", mean_std(&base.advantages).1)];
    if let Some(a) = &a_l {
        let (m, s) = mean_std(a);
        stats.extend([("adv_lyapunov_mean", m), ("adv_lyapunov_std", s)]);
    }
    if let Some(a) = &a_i {
        let (m, s) = mean_std(a);
        stats.extend([("adv_intrinsic_mean", m), ("adv_intrinsic_std", s)]);
    }
    let mixed = mix(&base.advantages, a_l.as_deref(), a_i.as_deref(), p);
    stats.push(("adv_mix_gae_corr", correlation(&mixed, &base.advantages)));
    Ok(stats)
}

#[cfg(test)]
#[path = "advantage_tests.rs"]
mod tests;

impl LtcAdvantageParams {
    /// The parameters from an estimator's params: γ, λ and the coefficients LTC's agent supplies (`beta1..3`,
    /// `lyapunov_alpha`, `lyapunov_k`, `control_dt`, `intrinsic_k`, `part_scale`); an error naming the first one
    /// missing.
    pub fn from_estimator_params(p: &EstimatorParams) -> CoreResult<Self> {
        Ok(Self {
            gamma: p.gamma,
            gae_lambda: p.gae_lambda,
            betas: [
                p.coefficient("beta1")?,
                p.coefficient("beta2")?,
                p.coefficient("beta3")?,
            ],
            dt: p.coefficient("control_dt")?,
            k: p.coefficient("lyapunov_k")?,
            alpha: p.coefficient("lyapunov_alpha")?,
            intrinsic_k: p.coefficient("intrinsic_k")?,
            part_scale: PartScale::from_coefficient(p.coefficient("part_scale")?)?,
        })
    }
}

fn build(term: LtcTerm, p: &EstimatorParams) -> CoreResult<Box<dyn AdvantageEstimator>> {
    Ok(Box::new(LtcEstimator {
        term,
        params: LtcAdvantageParams::from_estimator_params(p)?,
    }))
}

/// LTC's estimators as registry entries: `lyapunov`, `intrinsic`, `hybrid`.
pub fn ltc_estimator_entries() -> Vec<EstimatorEntry> {
    vec![
        EstimatorEntry {
            name: "lyapunov",
            description: "LTC's Lyapunov stability advantage A_L alone (Eq. 9); needs algo.name = \"ltc\"",
            build: |p| build(LtcTerm::Lyapunov, p),
        },
        EstimatorEntry {
            name: "intrinsic",
            description: "LTC's intrinsic advantage A_I alone (Eq. 6); needs algo.name = \"ltc\"",
            build: |p| build(LtcTerm::Intrinsic, p),
        },
        EstimatorEntry {
            name: "hybrid",
            description: "LTC's hybrid advantage β1·GAE + β2·A_L + β3·A_I (Eq. 10); needs algo.name = \"ltc\"",
            build: |p| build(LtcTerm::Hybrid, p),
        },
    ]
}
