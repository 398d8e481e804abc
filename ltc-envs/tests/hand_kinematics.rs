//! Hand kinematics against MuJoCo's forward kinematics (`shared/reference/shadow_fk_samples.csv`).

use std::path::PathBuf;

use ltc_envs::hand::{HandModel, NUM_JOINTS, fingertip_sites_forearm};

fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference")
}

#[test]
fn fingertips_match_mujoco_within_1mm() {
    let path = reference_dir().join("shadow_fk_samples.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "reference file {} is missing ({e}); it ships in shared/reference",
            path.display()
        )
    });
    let model = HandModel::embedded().expect("embedded hand loads");
    let mut rows = 0;
    let mut worst = 0.0_f32;
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let v: Vec<f32> = line
            .split(',')
            .map(|x| x.trim().parse().expect("number"))
            .collect();
        assert!(v.len() >= NUM_JOINTS + 15, "row too short");
        let tips = fingertip_sites_forearm(&model, &v[..NUM_JOINTS]).expect("fk");
        for (k, tip) in tips.iter().enumerate() {
            let want = &v[NUM_JOINTS + 3 * k..NUM_JOINTS + 3 * k + 3];
            let err =
                ((tip.x - want[0]).powi(2) + (tip.y - want[1]).powi(2) + (tip.z - want[2]).powi(2))
                    .sqrt();
            worst = worst.max(err);
            assert!(
                err < 1e-3,
                "row {rows} tip {k}: rapier {tip:?} vs MuJoCo {want:?} ({:.3} mm)",
                err * 1e3
            );
        }
        rows += 1;
    }
    assert!(rows >= 5, "expected at least 5 sample rows, got {rows}");
    eprintln!(
        "fingertip FK: {rows} rows, worst error {:.4} mm",
        worst * 1e3
    );
}

#[test]
fn model_structure_and_actuator_order() {
    let model = HandModel::embedded().expect("embedded hand loads");
    assert_eq!(model.joint_names().len(), 24);
    let names: Vec<&str> = model.actuators().iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names[0], "robot0:A_WRJ1");
    assert_eq!(names[19], "robot0:A_THJ0");
    let joints: Vec<usize> = model.actuators().iter().map(|a| a.joint).collect();
    assert_eq!(
        joints,
        vec![
            0, 1, 2, 3, 4, 6, 7, 8, 10, 11, 12, 14, 15, 16, 17, 19, 20, 21, 22, 23
        ]
    );
    let targets = model.action_to_targets(&[-1.0; 20]).expect("targets");
    assert!((targets[0] + 0.489).abs() < 1e-6 && (targets[19] + 1.571).abs() < 1e-6);
    let targets = model.action_to_targets(&[3.0; 20]).expect("targets");
    assert!((targets[0] - 0.14).abs() < 1e-6, "actions clamp to [-1, 1]");
    // The §6.0 mount transform: forearm 0.01 m below the base origin, fingers along -y.
    let m = model.forearm_in_base();
    assert!((m.translation.z + 0.01).abs() < 1e-6);
    let along = m.rotation * rapier3d::math::Vector::Z;
    assert!(
        (along.y + 1.0).abs() < 1e-5,
        "forearm z axis maps to -y, got {along:?}"
    );
}

#[test]
fn a_missing_hand_file_names_the_file() {
    let Err(err) = HandModel::load(Some(std::path::Path::new("/nonexistent/hand.xml"))) else {
        panic!("loading a missing file must fail");
    };
    assert!(err.to_string().contains("/nonexistent/hand.xml"), "{err}");
    let empty = HandModel::from_xml(
        "<mujoco><worldbody/></mujoco>",
        std::path::Path::new("empty_hand.xml"),
        std::path::Path::new("."),
    );
    let Err(err) = empty else {
        panic!("a hand file without joints must be rejected");
    };
    assert!(
        err.to_string().contains("empty_hand.xml") && err.to_string().contains("24"),
        "{err}"
    );
}
