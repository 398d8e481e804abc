use super::*;

fn view<'a>(
    r: &'a [f32],
    v: &'a [f32],
    nv: &'a [f32],
    te: &'a [bool],
    tr: &'a [bool],
    extras: &'a [(&'a str, &'a [f32])],
) -> RolloutView<'a> {
    RolloutView {
        num_steps: r.len(),
        num_envs: 1,
        rewards: r,
        values: v,
        next_values: nv,
        terminated: te,
        truncated: tr,
        extras,
    }
}

fn params(betas: [f32; 3]) -> LtcAdvantageParams {
    LtcAdvantageParams {
        gamma: 0.9,
        gae_lambda: 0.95,
        betas,
        dt: 0.5,
        k: 0.5,
        alpha: 0.5,
        intrinsic_k: 2.0,
        part_scale: PartScale::Raw,
    }
}

#[test]
fn k_schedule_hits_its_endpoints_and_clamps() {
    assert_eq!(lyapunov_k(0.0, 0.1, 1.0), 0.1);
    assert_eq!(lyapunov_k(1.0, 0.1, 1.0), 1.0);
    assert!((lyapunov_k(0.5, 0.1, 1.0) - 0.55).abs() < 1e-7);
    assert_eq!(lyapunov_k(-3.0, 0.1, 1.0), 0.1);
    assert_eq!(lyapunov_k(7.0, 0.1, 1.0), 1.0);
}

#[test]
fn lie_derivative_is_the_finite_difference() {
    assert_eq!(lie_derivative(1.0, 0.5, 0.25), -2.0);
    assert_eq!(lie_derivative(0.0, 0.1, 0.05), 0.1 / 0.05);
}

#[test]
fn lyapunov_advantage_is_clipped_by_k_v_alpha() {
    // V_L = 4, α = 0.5, k = 0.5: bound = 0.5 · 2 = 1. A fast decrease (−L_f = (4 − 0)/0.5 = 8) is clipped to 1.
    assert_eq!(lyapunov_advantage(4.0, 0.0, 0.5, 0.5, 0.5), 1.0);
    // A slow decrease (−L_f = (4 − 3.9)/0.5 = 0.2) is below the bound and passes.
    assert!((lyapunov_advantage(4.0, 3.9, 0.5, 0.5, 0.5) - 0.2).abs() < 1e-5);
    // An increase is a negative advantage, never clipped from below.
    assert!((lyapunov_advantage(4.0, 5.0, 0.5, 0.5, 0.5) + 2.0).abs() < 1e-6);
}

#[test]
fn lyapunov_advantage_at_zero_and_negative_v_has_zero_bound() {
    // V_L^α at 0 is 0 (no NaN from 0^0.7), so a decrease earns nothing and an increase is penalised.
    assert_eq!(lyapunov_advantage(0.0, -1.0, 1.0, 1.0, 0.7), 0.0);
    assert_eq!(lyapunov_advantage(0.0, 1.0, 1.0, 1.0, 0.7), -1.0);
    let a = lyapunov_advantage(-0.5, -1.0, 1.0, 1.0, 0.7);
    assert!(a.is_finite() && a == 0.0, "{a}");
}

#[test]
fn intrinsic_advantage_is_clipped_at_zero_and_terminal_next_value_is_zero() {
    assert_eq!(intrinsic_advantage(1.0, 3.0, false, 2.0), 0.0);
    assert_eq!(intrinsic_advantage(3.0, 1.0, false, 2.0), -4.0);
    // terminated: V(s_{t+1}) = 0 whatever the stored next value
    assert_eq!(intrinsic_advantage(1.0, 3.0, true, 2.0), -2.0);
    // truncated (not terminated): the final observation's value counts
    assert_eq!(intrinsic_advantage(1.0, 0.5, false, 2.0), -1.0);
}

#[test]
fn betas_are_validated_with_their_names() {
    assert!(check_betas("algo.ltc", [0.5, 0.3, 0.2]).is_ok());
    assert!(check_betas("algo.ltc", [1.0, 0.0, 0.0]).is_ok());
    let e = check_betas("algo.ltc", [0.5, 0.5, 0.5]).expect_err("sum 1.5");
    assert!(
        e.contains("algo.ltc.beta1 = 0.5") && e.contains("sum to 1.5"),
        "{e}"
    );
    let e = check_betas("algo.ltc", [1.2, -0.2, 0.0]).expect_err("out of range");
    assert!(
        e.contains("[0, 1]") && e.contains("algo.ltc.beta2 = -0.2"),
        "{e}"
    );
}

#[test]
fn hybrid_mixes_the_three_terms_and_keeps_gae_returns() {
    let r = [1.0, 0.0];
    let v = [2.0, 1.0];
    let nv = [1.0, 3.0];
    let te = [false, true];
    let tr = [false, false];
    let vl = [4.0, 1.0];
    let vl_next = [3.9, 2.0];
    let extras: [(&str, &[f32]); 2] = [(EXTRA_LYAPUNOV, &vl), (EXTRA_LYAPUNOV_NEXT, &vl_next)];
    let view = view(&r, &v, &nv, &te, &tr, &extras);
    let betas = [0.5, 0.3, 0.2];
    let hybrid = LtcEstimator {
        term: LtcTerm::Hybrid,
        params: params(betas),
    };
    let got = hybrid.estimate(&view).expect("hybrid");
    let g = gae(&view, 0.9, 0.95).expect("gae");
    // by hand: A_L = [min(0.5·2, 0.2), min(0.5·1, −2)] = [0.2, −2]; A_I = [min(2·(1 − 2), 0), min(2·(0 − 1), 0)]
    let a_l = [0.2f32, -2.0];
    let a_i = [-2.0f32, -2.0];
    for i in 0..2 {
        let want = 0.5 * g.advantages[i] + 0.3 * a_l[i] + 0.2 * a_i[i];
        assert!(
            (got.advantages[i] - want).abs() < 1e-5,
            "{i}: {} vs {want}",
            got.advantages[i]
        );
    }
    assert_eq!(got.returns, g.returns);
    // β = (1, 0, 0) is GAE exactly, and needs no Lyapunov signal
    let plain = LtcEstimator {
        term: LtcTerm::Hybrid,
        params: params([1.0, 0.0, 0.0]),
    };
    let no_extras = RolloutView {
        extras: &[],
        ..view
    };
    assert_eq!(plain.estimate(&no_extras).expect("gae only"), g);
}

#[test]
fn lyapunov_term_without_its_signal_is_an_error() {
    let r = [1.0];
    let z = [0.0];
    let f = [false];
    let est = LtcEstimator {
        term: LtcTerm::Lyapunov,
        params: params([0.0, 1.0, 0.0]),
    };
    let e = est
        .estimate(&view(&r, &z, &z, &f, &f, &[]))
        .expect_err("no signal");
    assert!(e.to_string().contains("lyapunov"), "{e}");
}

/// A three-step rollout with Lyapunov signals, for the scaling and statistics tests.
fn three_steps() -> [Vec<f32>; 5] {
    [
        vec![1.0, 0.0, 0.5], // rewards
        vec![2.0, 1.0, 0.0], // values
        vec![1.0, 0.0, 3.0], // next values
        vec![4.0, 1.0, 2.0], // V_L
        vec![3.9, 2.0, 1.0], // V_L next
    ]
}

#[test]
fn gae_std_scaling_gives_each_part_gae_spread_before_the_mix() {
    let [r, v, nv, vl, vln] = three_steps();
    let (te, tr) = ([false; 3], [false; 3]);
    let extras: [(&str, &[f32]); 2] = [(EXTRA_LYAPUNOV, &vl), (EXTRA_LYAPUNOV_NEXT, &vln)];
    let view = view(&r, &v, &nv, &te, &tr, &extras);
    let mut p = params([0.5, 0.3, 0.2]);
    p.part_scale = PartScale::GaeStd;
    let got = LtcEstimator {
        term: LtcTerm::Hybrid,
        params: p.clone(),
    }
    .estimate(&view)
    .expect("hybrid");
    let g = gae(&view, p.gamma, p.gae_lambda).expect("gae").advantages;
    let a_l = lyapunov_advantages(&view, p.dt, p.k, p.alpha).expect("A_L");
    let a_i = intrinsic_advantages(&view, p.intrinsic_k).expect("A_I");
    let std = |x: &[f32]| mean_std(x).1 as f32;
    let (sl, si) = (std(&g) / std(&a_l), std(&g) / std(&a_i));
    assert!(
        sl.is_finite() && si.is_finite() && (sl - 1.0).abs() > 0.1,
        "{sl} {si}"
    );
    for i in 0..3 {
        let want = 0.5 * g[i] + 0.3 * sl * a_l[i] + 0.2 * si * a_i[i];
        assert!(
            (got.advantages[i] - want).abs() < 1e-5,
            "{i}: {} vs {want}",
            got.advantages[i]
        );
    }
    // A part with no spread is left as it is (no division by zero).
    let flat_next: Vec<f32> = vl.iter().map(|x| x - 1.0 / 60.0).collect();
    let flat: [(&str, &[f32]); 2] = [(EXTRA_LYAPUNOV, &vl), (EXTRA_LYAPUNOV_NEXT, &flat_next)];
    let flat_view = RolloutView {
        extras: &flat,
        ..view
    };
    let mut q = params([0.9, 0.1, 0.0]);
    q.part_scale = PartScale::GaeStd;
    q.dt = 1.0;
    q.k = 100.0;
    let out = LtcEstimator {
        term: LtcTerm::Hybrid,
        params: q,
    }
    .estimate(&flat_view)
    .expect("flat");
    assert!(out.advantages.iter().all(|a| a.is_finite()));
}

#[test]
fn part_stats_report_each_terms_spread_and_the_mix_correlation() {
    let [r, v, nv, vl, vln] = three_steps();
    let (te, tr) = ([false; 3], [false; 3]);
    let extras: [(&str, &[f32]); 2] = [(EXTRA_LYAPUNOV, &vl), (EXTRA_LYAPUNOV_NEXT, &vln)];
    let view = view(&r, &v, &nv, &te, &tr, &extras);
    let p = params([0.5, 0.3, 0.2]);
    let stats = part_stats(&view, &p).expect("stats");
    let keys: Vec<&str> = stats.iter().map(|(k, _)| *k).collect();
    assert_eq!(
        keys,
        [
            "adv_gae_std",
            "adv_lyapunov_mean",
            "adv_lyapunov_std",
            "adv_intrinsic_mean",
            "adv_intrinsic_std",
            "adv_mix_gae_corr"
        ]
    );
    let a_l = lyapunov_advantages(&view, p.dt, p.k, p.alpha).expect("A_L");
    let (m, s) = mean_std(&a_l);
    assert!((stats[1].1 - m).abs() < 1e-9 && (stats[2].1 - s).abs() < 1e-9);
    let corr = stats[5].1;
    assert!((-1.0..=1.0).contains(&corr) && corr < 0.999, "{corr}");
    // GAE alone: no part statistics beside its own, and the mix is A_GAE (correlation 1).
    let only = part_stats(
        &RolloutView {
            extras: &[],
            ..view
        },
        &params([1.0, 0.0, 0.0]),
    )
    .expect("gae");
    assert_eq!(only.len(), 2);
    assert!((only[1].1 - 1.0).abs() < 1e-9, "{only:?}");
}
