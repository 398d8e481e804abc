//! `manifest.json`: what produced a run — the build (git revision, compiler, locked versions, physics forks, NN
//! engine), the machine (CPU vector extensions, threads), the command line, the seed and the times.
//!
//! The build facts are embedded by `build.rs` when the binary is compiled, so they describe the binary that ran,
//! wherever it is run from. Results differ between machines with and without AVX-512: the dense NN engine picks its
//! matrix kernels at run time (`gemm`, `pulp`), and kernels of different widths sum in different orders.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

/// The NN engine every registered agent trains with.
pub const NN_ENGINE: &str = "ltc_algos::nn::dense";

/// `(package, version)` of the ltc crates, the physics forks and the key numeric crates, from `Cargo.lock`.
const LOCKED_VERSIONS: &[(&str, &str)] = include!(concat!(env!("OUT_DIR"), "/locked_versions.rs"));

/// The manifest of one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    /// The git revision (`HEAD`, 40 hex digits) the binary was built from, or `unknown` when it was built outside
    /// a git checkout.
    pub git_revision: String,
    /// Whether tracked files differed from that revision when the binary was built.
    pub git_dirty: bool,
    /// The run seed.
    pub seed: u64,
    /// The command line as a user would retype it: `ltc-bench` and the arguments as given.
    pub command: String,
    /// How the binary was built.
    #[serde(default)]
    pub build: BuildInfo,
    /// The machine that ran it.
    #[serde(default)]
    pub host: HostInfo,
    /// Worker threads (`train.threads`).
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
    /// Why the run stopped early, when it failed (an env's or the agent's error); absent for a run that finished
    /// or is still running. The last periodic checkpoint is the one to resume from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The catch task's resolved constants (`EnvConfig::task_constants`), the ones a config leaves unset included;
    /// absent for other tasks and in manifests written before revision `1c3374e` (their resumes cannot check).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_constants: Option<BTreeMap<String, String>>,
}

/// How the binary was built (embedded at compile time).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BuildInfo {
    /// `rustc -V` of the compiler.
    pub rustc: String,
    /// The target triple.
    pub target: String,
    /// The cargo profile's base (`debug` or `release`).
    pub profile: String,
    /// The NN engine that trains (see [`NN_ENGINE`]).
    pub nn_engine: String,
    /// The physics forks, as `package version` (version `upstream+ltc.N`: N patches on the upstream release).
    pub physics_forks: Vec<String>,
    /// Locked versions of the ltc crates, the forks and the key numeric crates (several versions joined by `, `).
    pub versions: BTreeMap<String, String>,
    /// Whether the physics was built with rapier's `enhanced-determinism` (the `enhanced-determinism` feature;
    /// absent in manifests written before it was recorded: `false`, the default build).
    #[serde(default)]
    pub physics_enhanced_determinism: bool,
}

/// The machine a run ran on (detected at run time).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HostInfo {
    /// The CPU model (`model name` of `/proc/cpuinfo`), or `unknown`.
    pub cpu: String,
    /// The CPU's vector extensions among those the numeric crates dispatch on (e.g. `avx2`, `fma`, `avx512f`).
    pub vector_extensions: Vec<String>,
    /// Logical CPUs available to the process.
    pub logical_cpus: usize,
}

impl Manifest {
    /// A manifest for a run starting now: build and host facts filled in, no results yet.
    pub fn start(seed: u64, command: String, threads: usize, env_steps: u64) -> Self {
        Self {
            git_revision: env!("LTC_GIT_REVISION").into(),
            git_dirty: env!("LTC_GIT_DIRTY") == "true",
            seed,
            command,
            build: BuildInfo::embedded(),
            host: HostInfo::detect(),
            threads,
            start_utc: now_utc(),
            end_utc: String::new(),
            wall_s: 0.0,
            env_steps,
            resumed_from_step: (env_steps > 0).then_some(env_steps),
            final_eval_return_mean: None,
            final_eval_return_std: None,
            final_eval_success_rate: None,
            error: None,
            task_constants: None,
        }
    }
}

/// The task constants of `old` (a checkpoint's manifest) that differ from `new`, as `name: old → new`; empty when
/// either has none.
pub fn constant_changes(
    old: Option<&BTreeMap<String, String>>,
    new: Option<&BTreeMap<String, String>>,
) -> Vec<String> {
    let (Some(old), Some(new)) = (old, new) else {
        return Vec::new();
    };
    let keys: std::collections::BTreeSet<&String> = old.keys().chain(new.keys()).collect();
    keys.into_iter()
        .filter_map(|k| {
            let (a, b) = (old.get(k), new.get(k));
            (a != b).then(|| {
                let show = |v: Option<&String>| v.map_or("(none)".to_owned(), Clone::clone);
                format!("{k}: {} → {}", show(a), show(b))
            })
        })
        .collect()
}

impl BuildInfo {
    /// The facts `build.rs` embedded.
    pub fn embedded() -> Self {
        let mut versions: BTreeMap<String, String> = BTreeMap::new();
        for (name, version) in LOCKED_VERSIONS {
            versions
                .entry((*name).to_owned())
                .and_modify(|v| *v = format!("{v}, {version}"))
                .or_insert_with(|| (*version).to_owned());
        }
        Self {
            rustc: env!("LTC_RUSTC_VERSION").into(),
            target: env!("LTC_BUILD_TARGET").into(),
            profile: env!("LTC_BUILD_PROFILE").into(),
            nn_engine: NN_ENGINE.into(),
            physics_forks: LOCKED_VERSIONS
                .iter()
                .filter(|(_, v)| v.contains("+ltc."))
                .map(|(n, v)| format!("{n} {v}"))
                .collect(),
            versions,
            physics_enhanced_determinism: ltc_envs::ENHANCED_DETERMINISM,
        }
    }
}

impl HostInfo {
    /// Detects this machine's CPU.
    pub fn detect() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix("model name")?.split_once(':'))
                    .map(|(_, m)| m.trim().to_owned())
            })
            .unwrap_or_else(|| "unknown".into());
        Self {
            cpu,
            vector_extensions: vector_extensions(),
            logical_cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// What differs between the build and machine that wrote a checkpoint (`old`, from its manifest) and this
/// process's (`new`) in ways that change a run's bits: rapier's `enhanced-determinism` and the CPU's vector
/// extensions (the NN engine dispatches its kernels on them). One `key: old → new` per difference; empty when a
/// resumed run continues the same numbers. An old manifest that recorded no host (written before hosts were
/// recorded) is not compared on it.
pub fn bit_changes(old: (&BuildInfo, &HostInfo), new: (&BuildInfo, &HostInfo)) -> Vec<String> {
    let mut out = Vec::new();
    let (x, y) = (
        old.0.physics_enhanced_determinism,
        new.0.physics_enhanced_determinism,
    );
    if x != y {
        out.push(format!("build.physics_enhanced_determinism: {x} → {y}"));
    }
    let (a, b) = (&old.1.vector_extensions, &new.1.vector_extensions);
    if !a.is_empty() && a != b {
        out.push(format!(
            "host.vector_extensions: [{}] → [{}]",
            a.join(", "),
            b.join(", ")
        ));
    }
    out
}

/// The vector extensions of this CPU that matter to the numeric crates' run-time dispatch, in a fixed order.
pub fn vector_extensions() -> Vec<String> {
    let mut found: Vec<&str> = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! probe {
            ($($f:tt),*) => { $( if std::arch::is_x86_feature_detected!($f) { found.push($f); } )* };
        }
        probe!(
            "sse4.2",
            "avx",
            "avx2",
            "fma",
            "avx512f",
            "avx512bw",
            "avx512dq",
            "avx512vl",
            "avx512vnni"
        );
    }
    #[cfg(target_arch = "aarch64")]
    {
        macro_rules! probe {
            ($($f:tt),*) => { $( if std::arch::is_aarch64_feature_detected!($f) { found.push($f); } )* };
        }
        probe!("neon", "sve", "sve2");
    }
    found.into_iter().map(str::to_owned).collect()
}

/// `args` (the process's, the binary first) as a user would retype them: `ltc-bench`, then each argument, quoted
/// for a POSIX shell where it needs it.
pub fn command_line(args: impl IntoIterator<Item = String>) -> String {
    let mut words = vec!["ltc-bench".to_owned()];
    words.extend(args.into_iter().skip(1).map(|a| shell_quote(&a)));
    words.join(" ")
}

fn shell_quote(arg: &str) -> String {
    let plain = !arg.is_empty()
        && arg
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        arg.to_owned()
    } else {
        format!("'{}'", arg.replace('\'', r"'\''"))
    }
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

/// Writes the manifest atomically.
pub fn write(path: &Path, m: &Manifest) -> anyhow::Result<()> {
    let text = serde_json::to_vec_pretty(m)?;
    ltc_core::write_atomic(path, &text)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_names_the_binary_not_its_path_and_quotes_what_needs_it() {
        let args = [
            "/abs/target/release/ltc-bench",
            "run",
            "configs/x.toml",
            "--seed",
            "1",
        ];
        assert_eq!(
            command_line(args.map(String::from)),
            "ltc-bench run configs/x.toml --seed 1"
        );
        let args = [
            "ltc-bench",
            "run",
            "my runs/a.toml",
            "--set",
            "experiment.name=it's",
        ];
        assert_eq!(
            command_line(args.map(String::from)),
            r"ltc-bench run 'my runs/a.toml' --set 'experiment.name=it'\''s'"
        );
    }

    #[test]
    fn bit_changes_name_the_physics_build_and_the_vector_extensions() {
        let bits =
            |a: &Manifest, b: &Manifest| bit_changes((&a.build, &a.host), (&b.build, &b.host));
        let old = Manifest::start(0, "ltc-bench run x.toml".into(), 2, 0);
        let mut new = old.clone();
        assert!(bits(&old, &new).is_empty());
        new.build.physics_enhanced_determinism = !old.build.physics_enhanced_determinism;
        new.host.vector_extensions = vec!["sse4.2".into(), "avx512f".into()];
        let changes = bits(&old, &new);
        assert_eq!(changes.len(), 2, "{changes:?}");
        assert!(changes[0].starts_with("build.physics_enhanced_determinism: "));
        assert!(changes[1].starts_with("host.vector_extensions: ["));
        assert!(
            changes[1].ends_with("→ [sse4.2, avx512f]"),
            "{}",
            changes[1]
        );
        // A manifest from before hosts were recorded is not compared on the host.
        let mut older = old.clone();
        older.host = HostInfo::default();
        assert!(bits(&older, &old).is_empty());
        // Nor are the thread count, the command or the revision: they do not change the bits.
        new = old.clone();
        new.threads = 1;
        new.command = "ltc-bench run y.toml".into();
        new.git_revision = "0".repeat(40);
        assert!(bits(&old, &new).is_empty());
    }

    #[test]
    fn build_info_has_the_compiler_the_forks_and_the_engine() {
        let b = BuildInfo::embedded();
        assert!(b.rustc.starts_with("rustc 1."), "{}", b.rustc);
        assert_eq!(b.nn_engine, "ltc_algos::nn::dense");
        for fork in ["ltc-rapier3d 0.36.1+ltc.", "ltc-parry3d 0.31.1+ltc."] {
            assert!(
                b.physics_forks.iter().any(|f| f.starts_with(fork)),
                "{fork} missing from {:?}",
                b.physics_forks
            );
        }
        for crate_name in ["ltc-bench", "ltc-envs", "ltc-rapier3d", "gemm", "nalgebra"] {
            assert!(
                b.versions.contains_key(crate_name),
                "{crate_name}: {:?}",
                b.versions
            );
        }
        assert_eq!(b.versions["ltc-bench"], env!("CARGO_PKG_VERSION"));
    }

    #[test]
    fn the_revision_is_a_commit_hash_or_unknown() {
        let m = Manifest::start(3, "ltc-bench run x.toml".into(), 2, 0);
        let rev = &m.git_revision;
        assert!(
            rev == "unknown" || (rev.len() == 40 && rev.chars().all(|c| c.is_ascii_hexdigit())),
            "{rev}"
        );
        assert!(m.host.logical_cpus >= 1);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_extensions_match_the_cpu() {
        let ext = vector_extensions();
        assert_eq!(
            ext.iter().any(|e| e == "avx2"),
            std::arch::is_x86_feature_detected!("avx2")
        );
        assert_eq!(
            ext.iter().any(|e| e == "avx512f"),
            std::arch::is_x86_feature_detected!("avx512f")
        );
    }
}
