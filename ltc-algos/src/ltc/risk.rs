//! The empirical Lyapunov risk (paper Eq. 7, after Chang et al. 2019) and its gradient with respect to the
//! Lyapunov critic's outputs:
//!
//! `R = mean_t [max(−V_L(s_t), 0) + max(0, L_f V_L(s_t))] + mean_j V_L(s*_j)²`,
//! `L_f V_L(s_t) = (V_L(s_{t+1}) − V_L(s_t)) / Δt`,
//!
//! where `s*_j` are equilibrium states (the env defines them; one per sampled transition or fewer). The gradient is
//! a subgradient at the kinks (0 at exactly 0, as `max`'s derivative in PyTorch).

/// The risk's value, its three terms, and `∂R/∂V_L` of every input.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LyapunovRisk {
    /// `R`, the sum of the three terms.
    pub risk: f32,
    /// `mean max(−V_L(s_t), 0)`: positivity.
    pub positivity: f32,
    /// `mean max(0, L_f V_L(s_t))`: decrease along trajectories.
    pub decrease: f32,
    /// `mean V_L(s*)²`: zero at the equilibrium.
    pub equilibrium: f32,
    /// `∂R/∂V_L(s_t)`.
    pub grad_v: Vec<f32>,
    /// `∂R/∂V_L(s_{t+1})`.
    pub grad_v_next: Vec<f32>,
    /// `∂R/∂V_L(s*_j)`.
    pub grad_v_eq: Vec<f32>,
}

/// Computes the risk of a batch: `v[i] = V_L(s_t)`, `v_next[i] = V_L(s_{t+1})` of the true next observation,
/// `v_eq[j] = V_L(s*_j)`, and the control period `dt` (s). `v` and `v_next` must have equal, non-zero lengths and
/// `v_eq` must not be empty (the caller checks).
pub fn lyapunov_risk(v: &[f32], v_next: &[f32], v_eq: &[f32], dt: f32) -> LyapunovRisk {
    debug_assert_eq!(v.len(), v_next.len());
    let n = v.len().max(1) as f32;
    let m = v_eq.len().max(1) as f32;
    let mut out = LyapunovRisk {
        grad_v: vec![0.0; v.len()],
        grad_v_next: vec![0.0; v.len()],
        grad_v_eq: vec![0.0; v_eq.len()],
        ..LyapunovRisk::default()
    };
    let (mut pos, mut dec) = (0.0f64, 0.0f64);
    for i in 0..v.len() {
        if v[i] < 0.0 {
            pos -= f64::from(v[i]);
            out.grad_v[i] -= 1.0 / n;
        }
        let lie = (v_next[i] - v[i]) / dt;
        if lie > 0.0 {
            dec += f64::from(lie);
            out.grad_v[i] -= 1.0 / (dt * n);
            out.grad_v_next[i] += 1.0 / (dt * n);
        }
    }
    let mut eq = 0.0f64;
    for (j, &x) in v_eq.iter().enumerate() {
        eq += f64::from(x * x);
        out.grad_v_eq[j] = 2.0 * x / m;
    }
    out.positivity = (pos / f64::from(n)) as f32;
    out.decrease = (dec / f64::from(n)) as f32;
    out.equilibrium = (eq / f64::from(m)) as f32;
    out.risk = out.positivity + out.decrease + out.equilibrium;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_term_on_toy_values() {
        // positivity: only the negative V counts; decrease: only the rising pair; equilibrium: mean of squares
        let r = lyapunov_risk(&[-1.0, 2.0], &[-2.0, 2.5], &[0.5, -0.5], 0.5);
        assert_eq!(r.positivity, 0.5); // (1 + 0) / 2
        assert_eq!(r.decrease, 0.5); // (0 + 0.5/0.5) / 2
        assert_eq!(r.equilibrium, 0.25);
        assert_eq!(r.risk, 1.25);
    }

    #[test]
    fn a_decreasing_positive_candidate_with_zero_at_equilibrium_has_zero_risk() {
        let r = lyapunov_risk(&[3.0, 2.0, 1.0], &[2.0, 1.0, 0.0], &[0.0], 1.0 / 60.0);
        assert_eq!(r.risk, 0.0);
        assert!(r.grad_v.iter().chain(&r.grad_v_next).all(|&g| g == 0.0));
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let v = [-0.3f32, 0.8, 1.5];
        let vn = [-0.1f32, 0.2, 1.9];
        let ve = [0.4f32, -0.2];
        let dt = 0.25;
        let r = lyapunov_risk(&v, &vn, &ve, dt);
        let h = 1e-3f32;
        let fd = |f: &dyn Fn(f32) -> f32| (f(h) - f(-h)) / (2.0 * h);
        for i in 0..3 {
            let g = fd(&|d| {
                let mut x = v;
                x[i] += d;
                lyapunov_risk(&x, &vn, &ve, dt).risk
            });
            assert!(
                (g - r.grad_v[i]).abs() < 1e-2,
                "v[{i}]: {g} vs {}",
                r.grad_v[i]
            );
            let g = fd(&|d| {
                let mut x = vn;
                x[i] += d;
                lyapunov_risk(&v, &x, &ve, dt).risk
            });
            assert!(
                (g - r.grad_v_next[i]).abs() < 1e-2,
                "v_next[{i}]: {g} vs {}",
                r.grad_v_next[i]
            );
        }
        for j in 0..2 {
            let g = fd(&|d| {
                let mut x = ve;
                x[j] += d;
                lyapunov_risk(&v, &vn, &x, dt).risk
            });
            assert!(
                (g - r.grad_v_eq[j]).abs() < 1e-2,
                "v_eq[{j}]: {g} vs {}",
                r.grad_v_eq[j]
            );
        }
    }
}
