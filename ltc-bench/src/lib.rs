//! `ltc-bench`: the ltc command line as a library. Runs experiments from TOML files, validates configs, lists what
//! is known, and runs benchmarks. Exit codes: 0 success, 2 invalid input (config, flags, files), 1 failure while
//! running.
//!
//! The `ltc-bench` binary is [`cli_main`]. A crate that adds its own advantage estimator (or algorithm entry) makes
//! its own binary: register first (`ltc_algos::register_estimator`), then call [`cli_main`], and every command —
//! `run`, `list`, `validate` — knows the new name (`examples/downstream`).

mod action_stats;
mod bench;
mod cmd_bench_train;
mod cmd_catch;
mod cmd_compare;
mod cmd_eval;
mod cmd_hand;
mod cmd_objects;
mod cmd_render;
mod cmd_report;
mod cmd_slurm;
mod config;
mod grid;
mod grid_run;
mod manifest;
mod peer_mujoco;
mod plot;
mod plot_grid;
mod plot_objects;
mod protocol;
mod replay;
mod report_tables;
mod run;
mod summary;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::config::InputError;

/// Learning to throw and catch with two dexterous hands: experiments, configs and benchmarks.
#[derive(Debug, Parser)]
#[command(name = "ltc-bench", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train and evaluate every seed of an experiment file, or the cells of a grid file.
    Run(run::RunArgs),
    /// Rescan a results folder and write `report.md`: success beside the paper's numbers, and which orderings hold.
    Report(cmd_report::ReportArgs),
    /// Experiments from different folders side by side: learning curves, success bars and an evaluation table.
    Compare(cmd_compare::CompareArgs),
    /// Write a Slurm array script for a grid file (one array task per cell).
    Slurm(cmd_slurm::SlurmArgs),
    /// Check an experiment or grid file (every cell): prints `ok`, or the error and exits with 2.
    Validate {
        /// The experiment file.
        config: PathBuf,
        /// Override a key before validation (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// List the environments, algorithms and advantage estimators.
    List,
    /// Evaluate a finished run's policy or a reference policy (zero, random); prints one JSON line.
    Eval(cmd_eval::EvalArgs),
    /// Benchmarks; each prints one JSON line per case.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Print a catch task's observation and action layout, poses, reward constants and reset rules.
    Describe(cmd_catch::DescribeArgs),
    /// Draw the catch tasks' initial scenes (PNG, three orthographic views each).
    Render(cmd_render::RenderArgs),
    /// Draw one deterministic episode of a finished catch run's policy as a shaded 3-D GIF (optionally OBJ frames).
    Replay(replay::ReplayArgs),
    /// Print the object catalog; with `--out DIR` write the shape-feature CSV and figure.
    Objects(cmd_objects::ObjectsArgs),
    /// Print the five fingertip site positions (forearm frame, m) of a hand file for 24 joint angles, as JSON.
    HandFk(cmd_hand::HandFkArgs),
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// PPO training throughput on Pendulum-v1 (env steps/s), optionally beside Stable-Baselines3.
    PpoPendulum(bench::PendulumBenchArgs),
    /// SAC training throughput on Pendulum-v1, optionally beside Stable-Baselines3.
    SacPendulum(bench::PendulumBenchArgs),
    /// DDPG training throughput on Pendulum-v1, optionally beside Stable-Baselines3.
    DdpgPendulum(bench::PendulumBenchArgs),
    /// TRPO training throughput on Pendulum-v1, optionally beside sb3-contrib.
    TrpoPendulum(bench::PendulumBenchArgs),
    /// One MLP update (forward + backward + Adam), optionally beside PyTorch.
    Nn(bench::NnBenchArgs),
    /// Catch-task env steps per second with random actions.
    Env(cmd_catch::BenchEnvArgs),
    /// Shadow-style hand control steps per second (one hand; two hands and a box), optionally beside MuJoCo.
    Hand(cmd_hand::BenchHandArgs),
    /// End-to-end PPO training env steps per second on one task, with the time shares of env, acting and update.
    Train(cmd_bench_train::BenchTrainArgs),
}

fn list() -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    writeln!(out, "environments:")?;
    for e in ltc_envs::env_entries() {
        writeln!(out, "  {:<20} {}", e.id, e.description)?;
    }
    writeln!(out, "algorithms:")?;
    for a in ltc_algos::algo_entries() {
        writeln!(out, "  {:<20} {}", a.name, a.description)?;
    }
    writeln!(out, "advantage estimators:")?;
    for e in ltc_algos::estimator_entries() {
        writeln!(out, "  {:<20} {}", e.name, e.description)?;
    }
    Ok(())
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    let out = match &cli.command {
        Command::Run(a) => Some(&a.out),
        Command::Slurm(a) => Some(&a.out),
        Command::Render(a) => Some(&a.out),
        Command::Objects(a) => a.out.as_ref(),
        Command::Compare(a) => Some(&a.out),
        _ => None,
    };
    if let Some(out) = out {
        config::check_out_dir(out)?;
    }
    match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Validate { config, sets } => {
            if grid::is_grid(&config) {
                grid::cells(&config, std::path::Path::new("."), None, None, &sets)?;
            } else {
                config::load(&config, &sets)?;
            }
            use std::io::Write;
            writeln!(std::io::stdout().lock(), "ok")?;
            Ok(())
        }
        Command::List => list(),
        Command::Report(a) => cmd_report::run_report(&a),
        Command::Compare(a) => cmd_compare::run_compare(&a),
        Command::Slurm(a) => cmd_slurm::run_slurm(&a),
        Command::Eval(a) => cmd_eval::run_eval(&a),
        Command::Bench(BenchCommand::PpoPendulum(a)) => {
            bench::pendulum(&a, bench::PendulumAlgo::Ppo)
        }
        Command::Bench(BenchCommand::SacPendulum(a)) => {
            bench::pendulum(&a, bench::PendulumAlgo::Sac)
        }
        Command::Bench(BenchCommand::DdpgPendulum(a)) => {
            bench::pendulum(&a, bench::PendulumAlgo::Ddpg)
        }
        Command::Bench(BenchCommand::TrpoPendulum(a)) => {
            bench::pendulum(&a, bench::PendulumAlgo::Trpo)
        }
        Command::Bench(BenchCommand::Nn(a)) => bench::nn(&a),
        Command::Bench(BenchCommand::Env(a)) => cmd_catch::run_bench_env(&a),
        Command::Bench(BenchCommand::Hand(a)) => cmd_hand::run_bench_hand(&a),
        Command::Bench(BenchCommand::Train(a)) => cmd_bench_train::run_bench_train(&a),
        Command::HandFk(a) => cmd_hand::run_hand_fk(&a),
        Command::Describe(a) => cmd_catch::run_describe(&a),
        Command::Render(a) => cmd_render::run_render(&a),
        Command::Replay(a) => replay::run_replay(&a),
        Command::Objects(a) => cmd_objects::run_objects(&a),
    }
}

/// Parses the process's arguments and runs the command; the exit code as documented above. Installs the `tracing`
/// subscriber (logs to stderr, `RUST_LOG` filters).
pub fn cli_main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let input = e.chain().any(|c| {
                c.downcast_ref::<InputError>().is_some()
                    || c.downcast_ref::<ltc_core::ConfigError>().is_some()
            });
            eprintln!("error: {e:#}");
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}
