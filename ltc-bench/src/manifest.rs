//! `manifest.json`: what produced a run (git revision, seed, versions, command, times).

use std::path::Path;
use std::process::Command;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

/// The manifest of one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// `git rev-parse HEAD` of the working tree, or `unknown`.
    pub git_revision: String,
    /// Whether the working tree had uncommitted changes to tracked files.
    pub git_dirty: bool,
    /// The run seed.
    pub seed: u64,
    /// The command line.
    pub command: Vec<String>,
    /// Versions of ltc and of the numeric crates it uses.
    pub versions: Vec<(String, String)>,
    /// Worker threads.
    pub threads: usize,
    /// Start, UTC, ISO 8601.
    pub start_utc: String,
    /// End, UTC, ISO 8601 (empty while running).
    pub end_utc: String,
    /// Wall seconds of this process's part of the run.
    pub wall_s: f64,
    /// Environment steps done.
    pub env_steps: u64,
    /// Whether the run continued from a checkpoint.
    pub resumed_from_step: Option<u64>,
    /// Final evaluation: mean return.
    pub final_eval_return_mean: Option<f64>,
    /// Final evaluation: standard deviation of the returns.
    pub final_eval_return_std: Option<f64>,
    /// Final evaluation: success rate, where the task reports success.
    pub final_eval_success_rate: Option<f64>,
}

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

/// The current git revision and dirty flag.
pub fn git_state() -> (String, bool) {
    let rev = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    (rev, dirty)
}

/// The manifest at `path`, if there is a readable one.
pub fn read(path: &Path) -> Option<Manifest> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

/// Now as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn now_utc() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's civil-from-days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Versions recorded in every manifest.
pub fn versions() -> Vec<(String, String)> {
    vec![
        ("ltc".into(), env!("CARGO_PKG_VERSION").into()),
        ("burn".into(), "0.22.1".into()),
        ("rapier3d".into(), "0.36.1".into()),
        (
            "rustc".into(),
            option_env!("RUSTC_VERSION")
                .unwrap_or("see rust-toolchain")
                .into(),
        ),
    ]
}

/// Writes the manifest atomically.
pub fn write(path: &Path, m: &Manifest) -> anyhow::Result<()> {
    let text = serde_json::to_vec_pretty(m)?;
    ltc_core::write_atomic(path, &text)?;
    Ok(())
}
