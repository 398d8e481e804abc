//! `ltc-bench` with the Monte-Carlo estimator registered: every command of ltc-bench, and configs may select
//! `algo.ppo.advantage_estimator = "monte_carlo"`.

use std::process::ExitCode;

fn main() -> ExitCode {
    if let Err(e) = ltc_downstream_check::estimator::register() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    ltc_bench::cli_main()
}
