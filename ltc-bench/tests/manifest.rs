//! `manifest.json` and `summary.csv` record the build the binary came from, also when it runs outside the checkout.

use std::path::PathBuf;
use std::process::Command;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `git rev-parse HEAD` of the checkout, when it is one.
fn checkout_revision() -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(workspace())
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

#[test]
fn a_run_from_outside_the_checkout_records_the_build() {
    let dir = std::env::temp_dir().join(format!("ltc-manifest-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("mkdir");
    let config = workspace().join("configs/smoke.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_ltc-bench"))
        .current_dir(&dir)
        .env("RUST_LOG", "warn")
        .args([
            "run",
            config.to_str().expect("path"),
            "--out",
            "out",
            "--seed",
            "0",
        ])
        .args(["--set", "train.resume=false"])
        .output()
        .expect("run ltc-bench");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let m: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir.join("out/smoke/seed_0/manifest.json")).expect("manifest"),
    )
    .expect("json");

    let rev = m["git_revision"].as_str().expect("git_revision");
    match checkout_revision() {
        Some(head) => assert_eq!(rev, head, "the revision the binary was built from"),
        None => assert_eq!(rev, "unknown"),
    }
    assert!(m["git_dirty"].is_boolean());
    let summary = std::fs::read_to_string(dir.join("out/smoke/summary.csv")).expect("summary.csv");
    let last_row = summary.lines().nth(1).expect("a row");
    assert!(last_row.ends_with(&format!(",{rev}")), "{summary}");

    let command = m["command"].as_str().expect("command");
    assert!(command.starts_with("ltc-bench run "), "{command}");
    assert!(command.ends_with("--set train.resume=false"), "{command}");
    let build = &m["build"];
    let rustc = build["rustc"].as_str().expect("rustc");
    assert!(rustc.starts_with("rustc 1."), "{rustc}");
    assert_eq!(build["nn_engine"], "ltc_algos::nn::dense");
    let forks: Vec<&str> = build["physics_forks"]
        .as_array()
        .expect("forks")
        .iter()
        .filter_map(|f| f.as_str())
        .collect();
    assert!(
        forks
            .iter()
            .any(|f| f.starts_with("ltc-rapier3d 0.36.1+ltc.")),
        "{forks:?}"
    );
    assert!(build["versions"]["ltc-envs"].is_string(), "{build}");
    assert!(m["host"]["vector_extensions"].is_array(), "{}", m["host"]);
    let _ = std::fs::remove_dir_all(&dir);
}
