//! TRPO's pieces: conjugate gradient, the Jacobian-vector product, the Fisher-vector product against a
//! finite-difference Hessian-vector product of the KL, and the line search's acceptance rule.

use ltc_core::rng_for;
use rand::RngExt;

use super::natural::{
    backtracking_line_search, conjugate_gradient, dot, fisher_vector_product, mean_gaussian_kl,
};
use crate::nn::Activation;
use crate::nn::dense::Network;

fn random(n: usize, scale: f32, seed: u64) -> Vec<f32> {
    let mut rng = rng_for(seed, "trpo_test", 0);
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

#[test]
fn conjugate_gradient_solves_a_known_spd_system() {
    // A = MᵀM + I (20 × 20, symmetric positive definite), b = A x*.
    let n = 20;
    let m = random(n * n, 1.0, 1);
    let mut a = vec![0.0f32; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = (0..n).map(|k| m[k * n + i] * m[k * n + j]).sum::<f32>();
        }
        a[i * n + i] += 1.0;
    }
    let x_star = random(n, 1.0, 2);
    let mul = |v: &[f32]| -> Vec<f32> {
        (0..n)
            .map(|i| (0..n).map(|j| a[i * n + j] * v[j]).sum())
            .collect()
    };
    let b = mul(&x_star);
    let x = conjugate_gradient(|v| Ok(mul(v)), &b, 60, 1e-12).expect("cg");
    for (got, want) in x.iter().zip(&x_star) {
        assert!((got - want).abs() < 1e-3, "{got} vs {want}");
    }
    // Too few iterations leave a residual; a matrix that is not positive definite is an error.
    let few = conjugate_gradient(|v| Ok(mul(v)), &b, 2, 1e-12).expect("cg");
    assert!(few.iter().zip(&x_star).any(|(g, w)| (g - w).abs() > 1e-2));
    let neg = conjugate_gradient(|v| Ok(v.iter().map(|x| -x).collect()), &b, 5, 1e-12);
    assert!(neg.is_err());
}

/// A small tanh MLP, 3 → [8, 8] → 2, with random non-zero weights.
fn small_actor() -> Network {
    let mut rng = rng_for(7, "init", 0);
    let mut net = Network::new(3, &[8, 8], 2, Activation::Tanh, false, 1.0, 1.0, &mut rng);
    let p = random(net.params().len(), 0.5, 3);
    net.set_params(&p).expect("params");
    net
}

#[test]
fn jacobian_vector_product_matches_finite_differences() {
    let mut net = small_actor();
    let x = random(16 * 3, 1.0, 4);
    let theta = net.params().to_vec();
    let v = random(theta.len(), 1.0, 5);
    net.forward_train(&x);
    let mut jv = Vec::new();
    net.jvp(&v, &mut jv).expect("jvp");
    let eps = 1e-3f32;
    let at = |net: &mut Network, s: f32| -> Vec<f32> {
        let p: Vec<f32> = theta.iter().zip(&v).map(|(t, d)| t + s * d).collect();
        net.set_params(&p).expect("params");
        net.forward(&x).to_vec()
    };
    let (plus, minus) = (at(&mut net, eps), at(&mut net, -eps));
    for (k, &got) in jv.iter().enumerate() {
        let fd = (plus[k] - minus[k]) / (2.0 * eps);
        assert!(
            (got - fd).abs() < 2e-3 * (1.0 + fd.abs()),
            "{k}: {got} vs {fd}"
        );
    }
}

/// ∇_θ of the mean KL(π_θ ‖ π_old) over rows `x`, parameters `[mlp…, log σ…]`.
fn kl_grad(
    net: &mut Network,
    x: &[f32],
    log_std: &[f32],
    mean_old: &[f32],
    ls_old: &[f32],
) -> Vec<f32> {
    let a = log_std.len();
    let mean = net.forward_train(x).to_vec();
    let rows = (mean.len() / a) as f32;
    let d_mean: Vec<f32> = mean
        .iter()
        .zip(mean_old)
        .enumerate()
        .map(|(k, (&m, &o))| (m - o) / (2.0 * ls_old[k % a]).exp() / rows)
        .collect();
    net.zero_grad();
    net.backward(&d_mean, None);
    let mut g = net.grads().to_vec();
    g.extend(
        log_std
            .iter()
            .zip(ls_old)
            .map(|(&ln, &lo)| -1.0 + (2.0 * (ln - lo)).exp()),
    );
    g
}

#[test]
fn fisher_vector_product_matches_a_finite_difference_hessian_vector_product_of_the_kl() {
    let mut net = small_actor();
    let x = random(32 * 3, 1.0, 6);
    let ls_old = vec![-0.3f32, 0.2];
    let theta = net.params().to_vec();
    let mean_old = net.forward(&x).to_vec();
    let p = theta.len();
    let v = random(p + 2, 1.0, 8);
    net.forward_train(&x);
    let mut scratch = Vec::new();
    let fv = fisher_vector_product(&mut net, &ls_old, &v, 0.0, &mut scratch).expect("fvp");
    let damped = fisher_vector_product(&mut net, &ls_old, &v, 0.1, &mut scratch).expect("fvp");
    for k in 0..p + 2 {
        assert!((damped[k] - fv[k] - 0.1 * v[k]).abs() < 1e-5);
    }
    let eps = 1e-2f32;
    let grad_at = |net: &mut Network, s: f32| {
        let q: Vec<f32> = theta.iter().zip(&v).map(|(t, d)| t + s * d).collect();
        net.set_params(&q).expect("params");
        let ls: Vec<f32> = ls_old.iter().zip(&v[p..]).map(|(l, d)| l + s * d).collect();
        kl_grad(net, &x, &ls, &mean_old, &ls_old)
    };
    let (plus, minus) = (grad_at(&mut net, eps), grad_at(&mut net, -eps));
    let hv: Vec<f32> = plus
        .iter()
        .zip(&minus)
        .map(|(a, b)| (a - b) / (2.0 * eps))
        .collect();
    let err: f64 = fv
        .iter()
        .zip(&hv)
        .map(|(a, b)| f64::from(a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = dot(&hv, &hv).sqrt();
    assert!(norm > 1e-2, "{norm}");
    assert!(err < 1e-2 * norm, "‖Fv − Hv‖ = {err}, ‖Hv‖ = {norm}");
    // The KL itself is zero at the old policy and positive away from it.
    assert!(mean_gaussian_kl(&mean_old, &ls_old, &mean_old, &ls_old).abs() < 1e-9);
    let moved: Vec<f32> = mean_old.iter().map(|m| m + 0.1).collect();
    assert!(mean_gaussian_kl(&moved, &ls_old, &mean_old, &ls_old) > 0.0);
}

#[test]
fn line_search_keeps_the_kl_bound_and_rejects_a_worsening_step() {
    // KL grows as 0.04 c², the objective as c: with δ = 0.01 the first accepted fraction is 0.8⁴ (0.8³ = 0.512
    // gives KL 0.0105).
    let ls = backtracking_line_search(
        |c| Ok((f64::from(c), 0.04 * f64::from(c * c))),
        0.0,
        0.01,
        0.8,
        10,
    )
    .expect("ls");
    assert!(ls.accepted);
    assert_eq!(ls.tries, 5);
    assert!((ls.coef - 0.8f32.powi(4)).abs() < 1e-6);
    assert!(ls.kl < 0.01);
    // A step that only worsens the objective is never taken, however small its KL.
    let mut tried = Vec::new();
    let ls = backtracking_line_search(
        |c| {
            tried.push(c);
            Ok((-f64::from(c), 0.0))
        },
        0.0,
        0.01,
        0.8,
        10,
    )
    .expect("ls");
    assert!(!ls.accepted);
    assert_eq!((ls.tries, ls.coef, ls.kl), (10, 0.0, 0.0));
    assert_eq!(tried.len(), 10);
}
