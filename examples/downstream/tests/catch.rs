//! The catch env built and stepped from outside the ltc workspace.

use ltc_downstream_check::{catch_env, step_randomly};
use ltc_envs::catch::{OBS_DIM, Task};

#[test]
fn every_task_builds_and_steps_from_a_downstream_crate() {
    for task in Task::ALL {
        let mut env = catch_env(task);
        assert_eq!(env.spec().obs_dim, OBS_DIM, "{}", task.id());
        let report =
            step_randomly(env.as_mut(), 1, 1).unwrap_or_else(|e| panic!("{}: {e}", task.id()));
        assert_eq!(report.episodes, 1, "{}", task.id());
        assert!(report.steps >= 1, "{}: {report:?}", task.id());
    }
}
