//! Embeds what the binary was built from, for `manifest.json`: the git revision of the checkout and whether its
//! tracked files had uncommitted changes, the rustc version, and the versions of the ltc crates, the physics forks
//! and the key numeric dependencies as `Cargo.lock` pins them.
//!
//! Output (`cargo:rustc-env`): `LTC_GIT_REVISION` (40 hex digits, or `unknown` when not built from a git
//! checkout), `LTC_GIT_DIRTY` (`true`/`false`: whether the tracked sources, [`SOURCES`], had uncommitted changes),
//! `LTC_RUSTC_VERSION` (`rustc -V`), `LTC_BUILD_TARGET`, `LTC_BUILD_PROFILE`; and `$OUT_DIR/locked_versions.rs`, a
//! `&[(&str, &str)]` of package name and version.

// Cargo reads a build script's directives from its standard output.
#![allow(clippy::print_stdout)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// Packages whose locked versions the manifest records, besides every `ltc-*` package (the workspace crates and
/// the physics forks). The numeric crates are the ones whose code decides the numbers a run produces.
const KEY_PACKAGES: &[&str] = &[
    "nalgebra",
    "simba",
    "wide",
    "glamx",
    "gemm",
    "pulp",
    "burn",
    "safetensors",
    "rand",
    "rand_chacha",
    "rand_distr",
    "rayon",
    "mimalloc",
    "tobj",
    "urdf-rs",
    "mjcf-rs",
];

/// The workspace paths the binary is built from: watched for changes, and the ones `LTC_GIT_DIRTY` looks at.
const SOURCES: &[&str] = &[
    "Cargo.toml",
    "Cargo.lock",
    "ltc-core",
    "ltc-envs",
    "ltc-algos",
    "ltc-bench",
    "vendor",
];

fn main() {
    let manifest_dir = PathBuf::from(env("CARGO_MANIFEST_DIR"));
    let workspace = manifest_dir
        .parent()
        .expect("ltc-bench lives in the workspace folder")
        .to_path_buf();

    let rustc = env("RUSTC");
    let rustc_version = run(Command::new(&rustc).arg("-V"))
        .unwrap_or_else(|| panic!("`{rustc} -V` failed: cannot record the compiler version"));
    println!("cargo:rustc-env=LTC_RUSTC_VERSION={rustc_version}");
    println!("cargo:rustc-env=LTC_BUILD_TARGET={}", env("TARGET"));
    println!("cargo:rustc-env=LTC_BUILD_PROFILE={}", env("PROFILE"));
    println!("cargo:rerun-if-env-changed=RUSTC");

    let lock_path = workspace.join("Cargo.lock");
    println!("cargo:rerun-if-changed={}", lock_path.display());
    let lock = std::fs::read_to_string(&lock_path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", lock_path.display()));
    let versions = locked_versions(&lock);
    let mut out = String::from("&[\n");
    for (name, version) in &versions {
        out.push_str(&format!("    ({name:?}, {version:?}),\n"));
    }
    out.push_str("]\n");
    let out_path = PathBuf::from(env("OUT_DIR")).join("locked_versions.rs");
    std::fs::write(&out_path, out)
        .unwrap_or_else(|e| panic!("writing {}: {e}", out_path.display()));

    let (revision, dirty) = git_state(&workspace);
    println!("cargo:rustc-env=LTC_GIT_REVISION={revision}");
    println!("cargo:rustc-env=LTC_GIT_DIRTY={dirty}");
}

fn env(key: &str) -> String {
    std::env::var(key).unwrap_or_else(|_| panic!("cargo sets {key} for build scripts"))
}

/// Stdout of a successful command, trimmed.
fn run(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

/// `(name, version)` of every `ltc-*` and [`KEY_PACKAGES`] package in a `Cargo.lock`, sorted; a package locked in
/// several versions is listed once per version.
fn locked_versions(lock: &str) -> Vec<(String, String)> {
    let mut found = Vec::new();
    let mut name: Option<&str> = None;
    for line in lock.lines() {
        let line = line.trim();
        if line == "[[package]]" {
            name = None;
        } else if let Some(v) = line.strip_prefix("name = ") {
            name = Some(v.trim_matches('"'));
        } else if let Some(v) = line.strip_prefix("version = ")
            && let Some(n) = name.take()
            && (n.starts_with("ltc-") || KEY_PACKAGES.contains(&n))
        {
            found.push((n.to_owned(), v.trim_matches('"').to_owned()));
        }
    }
    found.sort();
    found
}

/// The checkout's `HEAD` and whether tracked files differ from it, or `("unknown", false)` outside git. Tells cargo
/// to rerun this script when a commit is made or checked out, the index changes, or a file of the crates changes
/// (the files the binary is built from; editing other tracked files leaves the flag as it was at the build).
fn git_state(workspace: &Path) -> (String, bool) {
    let git = |args: &[&str]| run(Command::new("git").arg("-C").arg(workspace).args(args));
    let Some(revision) = git(&["rev-parse", "HEAD"]) else {
        return ("unknown".into(), false);
    };
    let abs = |p: String| {
        let p = PathBuf::from(p);
        if p.is_absolute() {
            p
        } else {
            workspace.join(p)
        }
    };
    // A worktree has its own git dir (HEAD, index) and shares refs with the main one (`--git-common-dir`).
    let mut watched = Vec::new();
    if let Some(git_dir) = git(&["rev-parse", "--git-dir"]).map(abs) {
        watched.extend([git_dir.join("HEAD"), git_dir.join("index")]);
    }
    if let Some(common) = git(&["rev-parse", "--git-common-dir"]).map(abs) {
        watched.push(common.join("packed-refs"));
        if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
            watched.push(common.join(branch));
        }
    }
    watched.extend(SOURCES.iter().map(|p| workspace.join(p)));
    // A watched path that does not exist would rerun the script at every build.
    for p in watched.iter().filter(|p| p.exists()) {
        println!("cargo:rerun-if-changed={}", p.display());
    }
    // Only the sources count: a run writing its tracked results/ files while a binary builds does not make the
    // binary's code uncommitted.
    let mut args = vec![
        "--no-optional-locks",
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
    ];
    args.extend(SOURCES);
    let dirty = git(&args).is_some_and(|s| !s.is_empty());
    (revision, dirty)
}
