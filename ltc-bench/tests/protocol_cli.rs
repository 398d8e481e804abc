//! The `[protocol]` evaluation through the CLI: a finished catch run's `eval.csv` (META and each object alone),
//! rows added later by re-running the command or by `eval --protocol` without losing the earlier ones, and the
//! report's per-object table.

mod common;

use common::SMALL_PROTOCOL as SMALL;
use common::{run, run_config, text, tmp};

fn rows(dir: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("eval.csv")).expect("eval.csv");
    text.lines().skip(1).map(str::to_owned).collect()
}

#[test]
fn a_catch_run_writes_its_protocol_rows_and_later_runs_add_rows_without_losing_any() {
    let out = tmp("protocol");
    let o = run_config("configs/catch_underarm_ppo.toml", &out, SMALL);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let exp = out.join("catch_underarm_ppo");
    let dir = exp.join("seed_0");
    let first = rows(&dir);
    assert_eq!(first.len(), 12, "META and 11 test objects: {first:?}");
    assert!(first[0].starts_with("test,META,false,11,"), "{}", first[0]);
    assert!(
        first[1].starts_with("test,stapler,false,1,"),
        "{}",
        first[1]
    );
    assert!(first.iter().any(|r| r.starts_with("test,remote,false,1,")));

    assert!(
        !dir.join("replay.gif").exists(),
        "protocol.replay is off by default"
    );
    // The same command with the disturbance and the replay asked for: training is not repeated, one row is added.
    let sets = [
        SMALL,
        &["protocol.disturbance=true", "protocol.replay=true"],
    ]
    .concat();
    let o = run_config("configs/catch_underarm_ppo.toml", &out, &sets);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let second = rows(&dir);
    assert_eq!(&second[..12], &first[..], "earlier rows kept as they were");
    assert_eq!(second.len(), 13);
    assert!(
        second[12].starts_with("test,META,true,11,"),
        "{}",
        second[12]
    );

    // `eval --protocol` on the training split: ten rows printed and merged.
    let d = dir.to_str().expect("path");
    let o = run(&[
        "eval",
        d,
        "--protocol",
        "--split",
        "train",
        "--episodes",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 10);
    let third = rows(&dir);
    assert_eq!(third.len(), 23);
    assert!(third.iter().any(|r| r.starts_with("train,META,false,9,")));

    // `--protocol` does not mix with one object; the run's report shows the rows beside the paper.
    let o = run(&["eval", d, "--protocol", "--object", "apple"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = run(&["report", exp.to_str().expect("path")]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let md = std::fs::read_to_string(exp.join("report.md")).expect("report.md");
    assert!(md.contains("### underarm"), "{md}");
    assert!(md.contains("| train | META | 9 |"), "{md}");
    assert!(md.contains("| test | META (disturbed) | 11 |"), "{md}");
    assert!(md.contains("Held catches (`success_caught`"), "{md}");
    assert!(
        md.contains("| 80.47 |"),
        "the paper's META test number: {md}"
    );

    // Continued under a larger budget, the finished run's rows and replay (the old policy's) are kept under their
    // step, and the new final policy gets its own: the config's 13 rows, none of the old policy's train rows.
    let gif = std::fs::read(dir.join("replay.gif")).expect("replay.gif");
    let more = [&sets[..], &["train.total_env_steps=1152"]].concat();
    let mut flags: Vec<&str> = more.iter().flat_map(|s| ["--set", *s]).collect();
    flags.push("--allow-budget-change");
    let o = common::run_with_flags("configs/catch_underarm_ppo.toml", &out, &flags);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let old = std::fs::read_to_string(dir.join("eval.576.csv")).expect("eval.576.csv");
    assert_eq!(old.lines().skip(1).collect::<Vec<_>>(), third);
    assert_eq!(
        std::fs::read(dir.join("replay.576.gif")).expect("old gif"),
        gif
    );
    let fourth = rows(&dir);
    assert_eq!(fourth.len(), 13, "{fourth:?}");
    assert!(fourth.iter().all(|r| r.starts_with("test,")), "{fourth:?}");
    assert_ne!(&fourth[..12], &first[..], "evaluated anew");
    assert!(dir.join("replay.gif").is_file());
    std::fs::remove_dir_all(&out).ok();
}
