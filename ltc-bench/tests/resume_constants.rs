//! A catch run records its task's resolved constants in `manifest.json`, the ones its config leaves unset
//! included, and a resume under a binary that resolves them differently is refused with exit 2, naming each
//! changed constant (here a checkpoint whose recorded `dist_scale` differs from this binary's); `eval` goes on
//! under this binary's constants with a warning naming them. A manifest without the record (written before it
//! existed) resumes unchecked.

mod common;

use common::{SMALL_PROTOCOL, run_with_flags, text, tmp};

fn small() -> Vec<&'static str> {
    [SMALL_PROTOCOL, &["protocol.per_object=false"]].concat()
}

fn flags(sets: &[&str], extra: &[&'static str]) -> Vec<String> {
    let mut f: Vec<String> = sets
        .iter()
        .flat_map(|s| ["--set".to_owned(), (*s).to_owned()])
        .collect();
    f.extend(extra.iter().map(|s| (*s).to_owned()));
    f
}

fn run(out: &std::path::Path, sets: &[&str], extra: &[&'static str]) -> std::process::Output {
    let f = flags(sets, extra);
    let f: Vec<&str> = f.iter().map(String::as_str).collect();
    run_with_flags("configs/catch_underarm_ppo.toml", out, &f)
}

#[test]
fn a_resume_under_other_task_constants_is_refused_naming_them() {
    let out = tmp("resume_constants");
    let o = run(&out, &small(), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let path = out.join("catch_underarm_ppo/seed_0/manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("manifest")).expect("json");
    let recorded = m["task_constants"].clone();
    assert_eq!(
        recorded["dist_scale"], "50.0",
        "Underarm's, unset in the config"
    );
    assert_eq!(recorded["return_threshold"], "15.0");
    assert!(recorded["goal"].is_string() && recorded["reset.y_range"].is_string());

    // The checkpoint as an older binary with another dist_scale would have left it.
    m["task_constants"]["dist_scale"] = "40.0".into();
    std::fs::write(&path, serde_json::to_string(&m).expect("json")).expect("write");
    // Evaluated under this binary's constants, with a warning naming the difference.
    let dir = out.join("catch_underarm_ppo/seed_0");
    let o = common::run(&["eval", dir.to_str().expect("path"), "--episodes", "9"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("dist_scale: 40.0 → 50.0"), "{}", text(&o));
    let more = [&small()[..], &["train.total_env_steps=1152"]].concat();
    let o = run(&out, &more, &["--allow-budget-change"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(msg.contains("manifest.json"), "names the file: {msg}");
    assert!(msg.contains("dist_scale: 40.0 → 50.0"), "{msg}");
    assert!(
        !msg.contains("reward_k"),
        "only the changed constant: {msg}"
    );

    // Without the record (a manifest from before it existed) the resume is not checked and goes on.
    m.as_object_mut().expect("object").remove("task_constants");
    std::fs::write(&path, serde_json::to_string(&m).expect("json")).expect("write");
    let o = run(&out, &more, &["--allow-budget-change"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("manifest")).expect("json");
    assert_eq!(
        m["task_constants"], recorded,
        "recorded again by the resume"
    );
    std::fs::remove_dir_all(&out).ok();
}
