//! The MuJoCo peer (`shared/peers/mujoco_two_hands.py`): two Shadow Hands on fixed mounts and a free box, stepped at
//! 60 Hz control with 2 × 1/120 s substeps. `bench hand` and `bench env` run it in the same invocation, so their
//! ratios come from one run on one machine.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use serde_json::{Value, json};

/// Where the peer and its Python are.
#[derive(Args, Debug, Clone, Default)]
pub struct MujocoPeer {
    /// Also run `shared/peers/mujoco_two_hands.py` in the same run and print the ratio.
    #[arg(long)]
    pub mujoco: bool,
    /// Python of the peers venv (made by `shared/peers/setup.sh mujoco`). Default `~/.cache/ltc-peers/venv/bin/python`.
    #[arg(long)]
    pub mujoco_python: Option<PathBuf>,
    /// The peer script. Default `<workspace>/../shared/peers/mujoco_two_hands.py`.
    #[arg(long)]
    pub mujoco_script: Option<PathBuf>,
}

/// Which clock the peer times itself with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clock {
    /// `time.perf_counter`, as shipped.
    Wall,
    /// `time.thread_time`: the stepping thread's CPU time, for a shared machine.
    ThreadCpu,
}

impl Clock {
    /// The name used in the JSON lines.
    pub fn name(self) -> &'static str {
        match self {
            Self::Wall => "wall",
            Self::ThreadCpu => "thread_cpu",
        }
    }
}

/// The run time in seconds recorded in a Linux `schedstat` file (its first field, in nanoseconds).
fn schedstat_seconds(path: &Path) -> Option<f64> {
    let s = std::fs::read_to_string(path).ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// CPU time of the calling thread in seconds (Linux `/proc/thread-self/schedstat`), if available.
pub fn thread_cpu_seconds() -> Option<f64> {
    schedstat_seconds(Path::new("/proc/thread-self/schedstat"))
}

/// CPU time of this process's live threads in seconds (the sum of `/proc/self/task/*/schedstat`), if available.
pub fn process_cpu_seconds() -> Option<f64> {
    let mut total = 0.0;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        total += schedstat_seconds(&task.ok()?.path().join("schedstat"))?;
    }
    Some(total)
}

impl MujocoPeer {
    fn python(&self) -> PathBuf {
        self.mujoco_python.clone().unwrap_or_else(|| {
            PathBuf::from(std::env::var("HOME").unwrap_or_default())
                .join(".cache/ltc-peers/venv/bin/python")
        })
    }

    fn script(&self) -> PathBuf {
        self.mujoco_script.clone().unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/peers/mujoco_two_hands.py")
        })
    }

    /// Runs the peer once with `clock` and returns its JSON lines (one per case and control mode), each with a
    /// `clock` field added.
    pub fn run(&self, clock: Clock, seconds: f64, runs: usize) -> Result<Vec<Value>> {
        let (python, script) = (self.python(), self.script());
        let mut cmd = std::process::Command::new(&python);
        match clock {
            Clock::Wall => {
                cmd.arg(&script);
            }
            Clock::ThreadCpu => {
                let patch = "import sys,time; p=sys.argv[1]; sys.argv=sys.argv[1:]; time.perf_counter=time.thread_time; \
                             exec(compile(open(p).read(), p, 'exec'), {'__name__': '__main__', '__file__': p})";
                cmd.arg("-c").arg(patch).arg(&script);
            }
        }
        let res = cmd
            .arg("--seconds")
            .arg(seconds.to_string())
            .arg("--runs")
            .arg(runs.max(1).to_string())
            .output()
            .with_context(|| running(&python, &script))?;
        if !res.status.success() {
            bail!(
                "{} failed: {}",
                script.display(),
                String::from_utf8_lossy(&res.stderr)
            );
        }
        Ok(String::from_utf8_lossy(&res.stdout)
            .lines()
            .filter_map(|l| serde_json::from_str::<Value>(l).ok())
            .map(|mut v| {
                v["clock"] = json!(clock.name());
                v
            })
            .collect())
    }
}

fn running(python: &Path, script: &Path) -> String {
    format!(
        "running {} {} (make the venv with shared/peers/setup.sh mujoco)",
        python.display(),
        script.display()
    )
}

/// The peer's control steps per second for `case` (`rest` or `flight`) with random targets, from lines of
/// [`MujocoPeer::run`].
pub fn random_rate(lines: &[Value], case: &str) -> Option<f64> {
    lines
        .iter()
        .find(|v| v["case"].as_str() == Some(case) && v["ctrl"].as_str() == Some("random"))
        .and_then(|v| v["env_steps_per_s"].as_f64())
}
