//! `HandConfig` is a documented serde struct with defaults that rejects unknown keys.

use ltc_envs::hand::{BaseMode, HandConfig, ServoModel};

#[test]
fn empty_toml_gives_the_defaults_and_unknown_keys_are_rejected() {
    let cfg: HandConfig = toml::from_str("").expect("empty config");
    assert_eq!(cfg, HandConfig::default());
    assert_eq!(cfg.base, BaseMode::Free);
    assert_eq!(cfg.servo, ServoModel::Spring);
    assert!((cfg.solver.control_dt - 1.0 / 60.0).abs() < 1e-9);
    assert_eq!(
        (
            cfg.solver.substeps,
            cfg.solver.num_solver_iterations,
            cfg.solver.num_internal_pgs_iterations
        ),
        (1, 1, 4)
    );
    let cfg: HandConfig =
        toml::from_str("base = \"fixed\"\nservo = \"motor\"\n[solver]\nsubsteps = 2\n")
            .expect("partial");
    assert_eq!(
        (
            cfg.base,
            cfg.servo,
            cfg.solver.substeps,
            cfg.solver.num_internal_pgs_iterations
        ),
        (BaseMode::Fixed, ServoModel::Motor, 2, 4)
    );
    assert!(
        toml::from_str::<HandConfig>("hand_fiel = \"x.xml\"").is_err(),
        "a misspelt key must be rejected"
    );
    assert!(toml::from_str::<HandConfig>("[solver]\niterations = 3").is_err());
    let back: HandConfig =
        toml::from_str(&toml::to_string(&cfg).expect("serialise")).expect("round trip");
    assert_eq!(back, cfg);
}
