//! Guards for the patched rapier multibody path (`vendor/rapier3d/PATCHES.md`): the sparse mass-matrix assembly and
//! the sparse `LᵀDL` solve against an independent dense assembly, a contact-free free-base trajectory against
//! the one upstream rapier 0.36.1 produced, and the accuracy of holding the dynamics over a step's solver iterations.

use ltc_envs::hand::{BaseMode, HandConfig, HandModel, HandScene, SceneKind, SolverConfig};
use rapier3d::na::{DMatrix, DVector, Matrix3, Matrix6};
use rapier3d::prelude::*;

/// Upstream rapier 0.36.1's trajectory, written by [`free_base_trajectory_matches_upstream_rapier`] with
/// `LTC_RECORD_UPSTREAM_TRAJECTORY=<path>` in a copy of the workspace without the `[patch.crates-io]` entry.
const UPSTREAM_TRAJECTORY: &str = include_str!("data/hand_free_trajectory_upstream.csv");

fn free_hand() -> HandScene {
    free_hand_with(SolverConfig::default())
}

fn free_hand_with(solver: SolverConfig) -> HandScene {
    let model = HandModel::embedded().expect("embedded hand loads");
    let cfg = HandConfig {
        base: BaseMode::Free,
        solver,
        ..HandConfig::default()
    };
    HandScene::new(&model, &cfg, SceneKind::OneHand).expect("scene")
}

/// One control step with a changing base wrench (N, N·m) and new random joint targets every 10 steps.
fn drive(s: &mut HandScene, rng: &mut rand_chacha::ChaCha8Rng, step: usize) {
    if step.is_multiple_of(10) {
        s.random_targets(rng).expect("targets");
    }
    let t = step as Real / 60.0;
    let HandScene { world, hands, .. } = s;
    hands[0]
        .set_base_wrench(
            &mut world.bodies,
            Vector::new(3.0 * (2.0 * t).sin(), 2.0 * (3.0 * t).cos(), 1.0),
            Vector::new(0.05 * (5.0 * t).sin(), 0.03, -0.04 * (4.0 * t).cos()),
        )
        .expect("wrench");
    s.step();
}

fn hand_multibody(s: &HandScene) -> Multibody {
    let link = s
        .world
        .multibody_joints
        .rigid_body_link(s.hands[0].root_body())
        .expect("the forearm is a multibody link");
    s.world
        .multibody_joints
        .get_multibody(link.multibody)
        .expect("multibody")
        .clone()
}

/// `Σ_links Jᵀ·diag(m, I)·J + diag(armature)` from the public body jacobians and mass properties, in f64.
fn dense_mass_matrix(mb: &Multibody, bodies: &RigidBodySet) -> DMatrix<f64> {
    let n = mb.ndofs();
    let mut m = DMatrix::<f64>::zeros(n, n);
    for (i, link) in mb.links().enumerate() {
        let mprops = bodies[link.rigid_body_handle()].mass_properties();
        let mass = mprops.effective_mass();
        let ii = mprops.effective_angular_inertia();
        let inertia = Matrix3::new(
            ii.m11, ii.m12, ii.m13, ii.m12, ii.m22, ii.m23, ii.m13, ii.m23, ii.m33,
        );
        let mut m6 = Matrix6::<Real>::zeros();
        m6[(0, 0)] = mass.x;
        m6[(1, 1)] = mass.y;
        m6[(2, 2)] = mass.z;
        m6.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia);
        let j = mb.body_jacobian(i).map(f64::from);
        m += j.transpose() * m6.map(f64::from) * &j;
    }
    for d in 0..n {
        m[(d, d)] += f64::from(mb.armature()[d]);
    }
    m
}

#[test]
fn sparse_mass_matrix_and_solve_match_a_dense_assembly() {
    let mut s = free_hand();
    let mut rng = HandScene::rng(11);
    for step in 0..45 {
        drive(&mut s, &mut rng, step);
    }
    let mut mb = hand_multibody(&s);
    // Re-assembles the mass matrix with dt = 0 (no damping/spring diagonal), exactly `M + armature`.
    let inv_diag = mb.dof_inverse_inertia(&s.world.bodies);
    let n = mb.ndofs();
    assert_eq!(n, 30, "free base: 6 root + 24 hinge DoFs");
    let m = dense_mass_matrix(&mb, &s.world.bodies);
    let m_inv = m.clone().try_inverse().expect("M is invertible");

    // diag(M⁻¹) through rapier's LU of the sparse-assembled matrix.
    let mut worst_diag = 0.0_f64;
    for d in 0..n {
        let rel = (f64::from(inv_diag[d]) - m_inv[(d, d)]).abs() / m_inv[(d, d)].abs();
        worst_diag = worst_diag.max(rel);
    }

    // M⁻¹·b through the sparse LᵀDL solve (the constraint solver's path) and through the LU, for a few b.
    let mut worst_ltdl = 0.0_f64;
    let mut worst_lu = 0.0_f64;
    for k in 0..5 {
        let b = DVector::<Real>::from_fn(n, |i, _| ((i * 7 + k * 13) % 11) as Real / 5.0 - 1.0);
        let exact = &m_inv * b.map(f64::from);
        let mut x = b.clone();
        mb.solve_augmented_mass(&mut x);
        let mut x_lu = b.clone();
        mb.inv_augmented_mass().solve_mut(&mut x_lu);
        let rel = |x: &DVector<Real>| (x.map(f64::from) - &exact).norm() / exact.norm();
        worst_ltdl = worst_ltdl.max(rel(&x));
        worst_lu = worst_lu.max(rel(&x_lu));
    }
    eprintln!(
        "relative errors vs the dense f64 assembly: diag(M⁻¹) {worst_diag:.2e}, LᵀDL solve {worst_ltdl:.2e}, LU solve {worst_lu:.2e}"
    );
    // f32 factorisations of a matrix with 4 kg and 10 g links: rounding is ~1e-5; a wrong or missing block is O(1).
    assert!(worst_diag < 1e-3, "diag(M⁻¹) off by {worst_diag:.2e}");
    assert!(worst_ltdl < 1e-3, "LᵀDL solve off by {worst_ltdl:.2e}");
    assert!(worst_lu < 1e-3, "LU solve off by {worst_lu:.2e}");
}

/// 1.5 s of a free-base hand without contacts (joint limits, the DIP couplings, base wrench, Coriolis and
/// gyroscopic terms all active): joint angles (rad) and base position (m) every 10 control steps.
fn trajectory() -> Vec<Vec<Real>> {
    trajectory_with(SolverConfig::default())
}

fn trajectory_with(solver: SolverConfig) -> Vec<Vec<Real>> {
    let mut s = free_hand_with(solver);
    let mut rng = HandScene::rng(5);
    let mut rows = Vec::new();
    for step in 0..90 {
        drive(&mut s, &mut rng, step);
        if step % 10 == 9 {
            let mut row = s.joint_positions().expect("q");
            let base = s.hands[0].base_pose(&s.world.bodies).expect("base");
            row.extend([base.translation.x, base.translation.y, base.translation.z]);
            rows.push(row);
        }
    }
    rows
}

#[test]
fn free_base_trajectory_matches_upstream_rapier() {
    let rows = trajectory();
    if let Ok(path) = std::env::var("LTC_RECORD_UPSTREAM_TRAJECTORY") {
        let text: String = rows
            .iter()
            .map(|r| {
                r.iter()
                    .map(|x| format!("{x:e}"))
                    .collect::<Vec<_>>()
                    .join(",")
                    + "\n"
            })
            .collect();
        std::fs::write(&path, text).expect("write the recorded trajectory");
        return;
    }
    let upstream: Vec<Vec<Real>> = UPSTREAM_TRAJECTORY
        .lines()
        .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
        .collect();
    assert_eq!(upstream.len(), rows.len());
    assert!(rows.iter().zip(&upstream).all(|(a, b)| a.len() == b.len()));
    let (worst_q, worst_base) = worst_difference(&rows, &upstream);
    eprintln!(
        "largest difference to upstream rapier: joints {worst_q:.2e} rad, base {worst_base:.2e} m"
    );
    // Measured: 1.2e-7 rad / 6e-8 m (rounding: the patched path sums in another order). The bars leave room for
    // other builds (release, libm) while a changed term of the dynamics moves the joints by far more.
    assert!(
        worst_q < 1e-4,
        "joints differ from upstream rapier by {worst_q} rad"
    );
    assert!(
        worst_base < 1e-5,
        "base differs from upstream rapier by {worst_base} m"
    );
}

/// Largest joint (rad) and base (m) differences between two trajectories.
fn worst_difference(a: &[Vec<Real>], b: &[Vec<Real>]) -> (Real, Real) {
    let (mut q, mut base) = (0.0_f32, 0.0_f32);
    for (x, y) in a.iter().zip(b) {
        let n = x.len() - 3;
        for (u, v) in x[..n].iter().zip(&y[..n]) {
            q = q.max((u - v).abs());
        }
        for (u, v) in x[n..].iter().zip(&y[n..]) {
            base = base.max((u - v).abs());
        }
    }
    (q, base)
}

/// `multibody_dynamics_per_substep = false` (change 9 of `PATCHES.md`, the catch tasks' default) holds the mass
/// matrix and free accelerations over the solver iterations of a step. It must be exact with one iteration and, with
/// two, as close to a fine reference (4 × 1/240 s, dynamics refreshed) as rapier's own two iterations.
#[test]
fn dynamics_once_per_step_is_as_accurate_as_refreshing_them() {
    let cfg = |substeps, iterations, per_substep| SolverConfig {
        substeps,
        num_solver_iterations: iterations,
        multibody_dynamics_per_substep: per_substep,
        ..SolverConfig::default()
    };
    assert_eq!(
        trajectory_with(cfg(1, 1, false)),
        trajectory_with(cfg(1, 1, true)),
        "with one solver iteration the flag changes nothing"
    );
    let fine = trajectory_with(cfg(4, 2, true));
    let held = worst_difference(&trajectory_with(cfg(1, 2, false)), &fine);
    let refreshed = worst_difference(&trajectory_with(cfg(1, 2, true)), &fine);
    let literal = worst_difference(&trajectory_with(cfg(2, 1, true)), &fine);
    let coarse = worst_difference(&trajectory_with(cfg(1, 1, true)), &fine);
    eprintln!(
        "against 4 × 1/240 s: held {held:?}, refreshed {refreshed:?}, 2 × 1/120 s {literal:?}, 1/60 s {coarse:?} (rad, m)"
    );
    // Measured: joints 0.0082 (held), 0.043 (refreshed), 0.028 (2 × 1/120 s), 0.070 rad (1/60 s); the base differs by
    // 4.4–4.9e-5 m in every configuration.
    assert!(
        held.0 < literal.0 && held.0 < refreshed.0,
        "joints: held {} rad vs 2 × 1/120 s {} rad and refreshed {} rad",
        held.0,
        literal.0,
        refreshed.0
    );
    assert!(
        held.1 < 1.5 * literal.1,
        "base: held {} m vs 2 × 1/120 s {} m",
        held.1,
        literal.1
    );
}

/// `implicit_coriolis = false` (the catch tasks' default) makes the Coriolis, centrifugal and gyroscopic forces
/// explicit (rapier's energy check already falls back to that in most catch steps). In the catch tasks' step (one
/// step of two held 1/120 s iterations) it must stay as close to the fine reference (4 × 1/240 s, semi-implicit,
/// dynamics refreshed) as the semi-implicit solve, and it must change the trajectory (the flag is wired).
#[test]
fn explicit_coriolis_is_as_accurate_as_the_semi_implicit_solve() {
    let cfg = |substeps, iterations, per_substep, implicit_coriolis| SolverConfig {
        substeps,
        num_solver_iterations: iterations,
        multibody_dynamics_per_substep: per_substep,
        implicit_coriolis,
        ..SolverConfig::default()
    };
    let fine = trajectory_with(cfg(4, 2, true, true));
    let explicit = trajectory_with(cfg(1, 2, false, false));
    let implicit = trajectory_with(cfg(1, 2, false, true));
    assert_ne!(explicit, implicit, "the flag changes the dynamics");
    let e = worst_difference(&explicit, &fine);
    let i = worst_difference(&implicit, &fine);
    let between = worst_difference(&explicit, &implicit);
    eprintln!(
        "against 4 × 1/240 s: explicit {e:?}, semi-implicit {i:?}; explicit vs semi-implicit {between:?} (rad, m)"
    );
    // Measured: joints 0.00824 (explicit) vs 0.00825 rad, base 2.7e-5 vs 4.9e-5 m; the two differ by 9e-5 rad.
    assert!(
        e.0 < 1.5 * i.0 && e.1 < 1.5 * i.1,
        "explicit {e:?} vs semi-implicit {i:?} (rad, m)"
    );
}
