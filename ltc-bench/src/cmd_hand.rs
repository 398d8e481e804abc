//! `ltc-bench hand-fk` and `ltc-bench bench hand`: the Shadow-style hand's kinematics and its stepping throughput,
//! beside MuJoCo stepping the same two-hand scene (`shared/peers/mujoco_two_hands.py`) in the same run.

use std::io::Write;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use ltc_envs::hand::{
    BaseMode, HandConfig, HandModel, HandScene, NUM_JOINTS, SceneKind, ServoModel, SolverConfig,
    compare_to_reference, fingertip_sites_forearm,
};
use serde_json::json;

use crate::config::InputError;
use crate::peer_mujoco::{Clock, MujocoPeer, random_rate, thread_cpu_seconds};

/// `ltc-bench hand-fk <HAND_FILE> --joints q0,...,q23`.
#[derive(Args, Debug, Clone)]
pub struct HandFkArgs {
    /// MJCF hand file; `embedded` for the built-in `ltc-envs/assets/shadow_hand.xml`.
    pub hand_file: String,
    /// 24 joint angles in rad, comma separated, in model order (WRJ1, WRJ0, FFJ3 ... THJ0).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub joints: Vec<f32>,
}

/// Prints the five fingertip site positions (ff, mf, rf, lf, th) in metres in the forearm frame as JSON.
pub fn run_hand_fk(args: &HandFkArgs) -> Result<()> {
    if args.joints.len() != NUM_JOINTS {
        let msg = format!(
            "needs {NUM_JOINTS} comma-separated angles, got {}",
            args.joints.len()
        );
        return Err(InputError::new("--joints", msg).into());
    }
    let model = if args.hand_file == "embedded" {
        HandModel::embedded()?
    } else {
        HandModel::load(Some(std::path::Path::new(&args.hand_file)))
            .map_err(|e| InputError::new(args.hand_file.clone(), e.to_string()))?
    };
    let tips = fingertip_sites_forearm(&model, &args.joints)?;
    let names = ["ff", "mf", "rf", "lf", "th"];
    let mut obj = serde_json::Map::new();
    for (n, p) in names.iter().zip(tips.iter()) {
        obj.insert((*n).to_string(), json!([p.x, p.y, p.z]));
    }
    let out = json!({ "hand_file": model.source().display().to_string(), "frame": "forearm", "unit": "m", "tips": obj });
    writeln!(std::io::stdout().lock(), "{out}")?;
    Ok(())
}

/// The integration flags of `bench hand` and `bench env`; a flag left out keeps the scene's or the config's value.
#[derive(Args, Debug, Clone, Default)]
pub struct StepFlags {
    /// Physics steps per 1/60 s control step (default: the config's; 1 for the hand scene and the catch tasks).
    #[arg(long)]
    pub substeps: Option<usize>,
    /// rapier `num_solver_iterations` per physics step (default: the config's; hand scene 1, catch tasks 2).
    #[arg(long)]
    pub solver_iters: Option<usize>,
}

impl StepFlags {
    /// Overwrites `substeps` and `solver_iterations` with the flags that are given.
    pub fn apply(&self, substeps: &mut usize, solver_iterations: &mut usize) {
        if let Some(s) = self.substeps {
            *substeps = s;
        }
        if let Some(i) = self.solver_iters {
            *solver_iterations = i;
        }
    }
}

/// `ltc-bench bench hand`: control steps per second of one hand and of two facing hands with a free box.
#[derive(Args, Debug, Clone)]
pub struct BenchHandArgs {
    /// Seconds of stepping per run.
    #[arg(long, default_value_t = 3.0)]
    pub seconds: f64,
    /// Runs per case; the median is reported.
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Base of the hands: `fixed` (like the MuJoCo peer's mounted hands) or `free` (the catch tasks).
    #[arg(long, default_value = "fixed")]
    pub base: String,
    /// Physics steps and solver iterations (default: the hand scene's, 1 and 1).
    #[command(flatten)]
    pub step: StepFlags,
    /// rapier `num_internal_pgs_iterations`.
    #[arg(long)]
    pub pgs_iters: Option<usize>,
    /// Servo realisation: `spring` (implicit joint springs, default) or `motor` (rapier joint motors).
    #[arg(long, default_value = "spring")]
    pub servo: String,
    /// rapier `num_internal_stabilization_iterations`.
    #[arg(long)]
    pub stab_iters: Option<usize>,
    /// Keep the joints' `frictionloss` rows.
    #[arg(long)]
    pub frictionloss: bool,
    /// Compute the mass matrices and free accelerations once per physics step, not at every solver iteration.
    #[arg(long)]
    pub dynamics_once_per_step: bool,
    /// Explicit Coriolis, centrifugal and gyroscopic forces (the catch tasks' default), not rapier's semi-implicit
    /// solve with its energy check.
    #[arg(long)]
    pub explicit_coriolis: bool,
    /// CCD on the box.
    #[arg(long)]
    pub ccd: bool,
    /// Only the listed cases (comma separated from `one_hand,rest,flight`).
    #[arg(long, value_delimiter = ',')]
    pub cases: Vec<String>,
    /// The MuJoCo peer.
    #[command(flatten)]
    pub peer: MujocoPeer,
    /// Also measure accuracy against a reference of 4 solver iterations at 2 × 1/120 s (tracking error, wrist sag).
    #[arg(long)]
    pub accuracy: bool,
}

impl BenchHandArgs {
    fn hand_config(&self) -> Result<HandConfig> {
        let base = match self.base.as_str() {
            "fixed" => BaseMode::Fixed,
            "free" => BaseMode::Free,
            other => {
                return Err(InputError::new(
                    "--base",
                    format!("must be fixed or free, got {other:?}"),
                )
                .into());
            }
        };
        let servo = match self.servo.as_str() {
            "spring" => ServoModel::Spring,
            "motor" => ServoModel::Motor,
            other => {
                return Err(InputError::new(
                    "--servo",
                    format!("must be spring or motor, got {other:?}"),
                )
                .into());
            }
        };
        let mut d = SolverConfig::default();
        self.step
            .apply(&mut d.substeps, &mut d.num_solver_iterations);
        let solver = SolverConfig {
            num_internal_pgs_iterations: self.pgs_iters.unwrap_or(d.num_internal_pgs_iterations),
            num_internal_stabilization_iterations: self
                .stab_iters
                .unwrap_or(d.num_internal_stabilization_iterations),
            multibody_dynamics_per_substep: !self.dynamics_once_per_step,
            implicit_coriolis: !self.explicit_coriolis,
            ..d
        };
        Ok(HandConfig {
            base,
            servo,
            joint_frictionloss: self.frictionloss,
            solver,
            ..HandConfig::default()
        })
    }
}

/// The cases of the bench: (name, scene, relaunch period in control steps).
const CASES: [(&str, SceneKind, usize); 3] = [
    ("one_hand", SceneKind::OneHand, 0),
    ("rest", SceneKind::TwoHandsRest, 0),
    ("flight", SceneKind::TwoHandsFlight, 15),
];

/// One timed run: random targets every control step, like the peer.
/// Returns (control steps per wall second, control steps per thread-CPU second, finite).
fn timed_run(
    model: &HandModel,
    cfg: &HandConfig,
    kind: SceneKind,
    relaunch: usize,
    secs: f64,
    ccd: bool,
) -> Result<(f64, Option<f64>, bool)> {
    let mut scene = HandScene::new(model, cfg, kind)?;
    scene.set_object_ccd(ccd);
    let mut rng = HandScene::rng(0);
    for _ in 0..100 {
        scene.step();
    }
    let t0 = Instant::now();
    let c0 = thread_cpu_seconds();
    let mut n = 0usize;
    while t0.elapsed().as_secs_f64() < secs {
        for _ in 0..50 {
            scene.random_targets(&mut rng)?;
            if relaunch > 0 && n.is_multiple_of(relaunch) {
                scene.relaunch_object();
            }
            scene.step();
            n += 1;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = c0
        .zip(thread_cpu_seconds())
        .map(|(a, b)| n as f64 / (b - a).max(1e-9));
    Ok((n as f64 / wall, cpu, scene.is_finite()))
}

/// Runs the bench and prints JSON lines.
pub fn run_bench_hand(args: &BenchHandArgs) -> Result<()> {
    let cfg = args.hand_config()?;
    let model = HandModel::load(cfg.hand_file.as_deref())?;
    let mut out = std::io::stdout().lock();
    let mut rapier = Vec::new();
    for (name, kind, relaunch) in CASES {
        if !args.cases.is_empty() && !args.cases.iter().any(|c| c == name) {
            continue;
        }
        let mut rs = Vec::with_capacity(args.runs.max(1));
        let mut cpu = Vec::with_capacity(args.runs.max(1));
        let mut finite = true;
        for _ in 0..args.runs.max(1) {
            let (r, c, ok) = timed_run(&model, &cfg, kind, relaunch, args.seconds, args.ccd)?;
            rs.push(r);
            cpu.extend(c);
            finite &= ok;
        }
        rs.sort_by(f64::total_cmp);
        cpu.sort_by(f64::total_cmp);
        let median = rs[rs.len() / 2];
        let cpu_median = cpu.get(cpu.len() / 2).copied();
        rapier.push((name, median, cpu_median));
        let line = json!({
            "system": "rapier3d 0.36 (ltc hand)", "case": name, "ctrl": "random", "hands": if kind == SceneKind::OneHand { 1 } else { 2 },
            "base": args.base, "env_steps_per_s": median, "us_per_env_step": 1e6 / median, "runs": rs,
            "env_steps_per_cpu_s": cpu_median,
            "stat": format!("median of {}", rs.len()), "control_hz": 60, "solver": cfg.solver,
            "servo": args.servo, "frictionloss": cfg.joint_frictionloss, "box_ccd": args.ccd, "threads": 1, "finite": finite,
        });
        writeln!(out, "{line}")?;
    }
    if args.accuracy {
        let acc = compare_to_reference(&model, &cfg, 8, 0)?;
        writeln!(out, "{}", json!({ "accuracy": acc, "base": args.base }))?;
    }
    if args.peer.mujoco {
        run_mujoco(args, &rapier, &mut out)?;
    }
    Ok(())
}

/// Runs the MuJoCo peer twice: as shipped (wall clock) and with its clock swapped for the thread's CPU time, so both
/// systems can also be compared on CPU time when the machine is shared. Prints the peer's lines and the ratios.
fn run_mujoco(
    args: &BenchHandArgs,
    rapier: &[(&str, f64, Option<f64>)],
    out: &mut impl Write,
) -> Result<()> {
    for clock in [Clock::Wall, Clock::ThreadCpu] {
        let lines = args.peer.run(clock, args.seconds, args.runs)?;
        for v in &lines {
            writeln!(out, "{v}")?;
        }
        for &(case, wall, cpu) in rapier {
            let (Some(sps), Some(r)) = (
                random_rate(&lines, case),
                if clock == Clock::Wall {
                    Some(wall)
                } else {
                    cpu
                },
            ) else {
                continue;
            };
            let ratio = json!({ "ratio": "rapier / mujoco", "clock": clock.name(), "case": case, "ctrl": "random",
                "rapier": r, "mujoco": sps, "value": r / sps, "base": args.base });
            writeln!(out, "{ratio}")?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::StepFlags;

    #[test]
    fn step_flags_override_only_what_is_given() {
        let (mut substeps, mut iters) = (1, 2);
        StepFlags::default().apply(&mut substeps, &mut iters);
        assert_eq!((substeps, iters), (1, 2));
        let flags = StepFlags {
            substeps: None,
            solver_iters: Some(4),
        };
        flags.apply(&mut substeps, &mut iters);
        assert_eq!((substeps, iters), (1, 4));
        let flags = StepFlags {
            substeps: Some(3),
            solver_iters: None,
        };
        flags.apply(&mut substeps, &mut iters);
        assert_eq!((substeps, iters), (3, 4));
    }
}
