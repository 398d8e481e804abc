//! Each reset rule of bidexhands-facts §7.3 fires on a constructed state, and not on the start state.

use ltc_envs::catch::{ResetCause, ResetState, Task, check_reset};
use rapier3d::math::Vector;

fn start(task: Task) -> ResetState {
    let p = task.params();
    ResetState {
        object: p.object_start,
        goal: p.goal,
        roots: [p.thrower.pos, p.catcher.pos],
        palms: [p.thrower.palm(), p.catcher.palm()],
    }
}

fn fires(task: Task, f: impl Fn(&mut ResetState)) -> Option<ResetCause> {
    let mut s = start(task);
    f(&mut s);
    check_reset(&task.params().reset, &s)
}

#[test]
fn no_rule_fires_at_the_start_of_any_task() {
    for t in Task::ALL {
        assert_eq!(
            check_reset(&t.params().reset, &start(t)),
            None,
            "{}",
            t.id()
        );
    }
}

#[test]
fn object_height_rules() {
    let floors = [
        (Task::Overarm, 0.8),
        (Task::Underarm, 0.1),
        (Task::Abreast, 0.2),
        (Task::Under2Overarm, 0.2),
        (Task::Overarm2Abreast, 0.3),
        (Task::Overarmout45, 0.6),
    ];
    for (t, z) in floors {
        assert_eq!(
            fires(t, |s| s.object.z = z),
            Some(ResetCause::ObjectLow),
            "{}",
            t.id()
        );
        assert_eq!(fires(t, |s| s.object.z = z + 0.01), None, "{}", t.id());
    }
    assert_eq!(
        fires(Task::Overarm, |s| s.object.z = 1.5),
        Some(ResetCause::ObjectHigh)
    );
    assert_eq!(
        fires(Task::Overarmout45, |s| s.object.z = 1.4),
        Some(ResetCause::ObjectHigh)
    );
    assert_eq!(
        fires(Task::Abreast, |s| s.object.z = 3.0),
        None,
        "Abreast has no ceiling"
    );
    assert_eq!(
        fires(Task::Underarm, |s| s.object = Vector::NAN),
        Some(ResetCause::ObjectLow)
    );
}

#[test]
fn object_box_rules() {
    assert_eq!(
        fires(Task::Overarm, |s| s.object.x = s.goal.x + 0.2),
        Some(ResetCause::ObjectSideways)
    );
    assert_eq!(fires(Task::Overarm, |s| s.object.x = s.goal.x - 0.19), None);
    assert_eq!(
        fires(Task::Underarm, |s| s.object.x = 0.3),
        Some(ResetCause::ObjectSideways)
    );
    assert_eq!(
        fires(Task::Overarm, |s| s.object.y = 0.1),
        Some(ResetCause::ObjectOutOfRangeY)
    );
    assert_eq!(
        fires(Task::Overarm, |s| s.object.y = -0.9),
        Some(ResetCause::ObjectOutOfRangeY)
    );
    assert_eq!(
        fires(Task::Underarm, |s| s.object.y = -0.35),
        Some(ResetCause::ObjectOutOfRangeY)
    );
    assert_eq!(
        fires(Task::Overarmout45, |s| s.object.y = 0.4),
        Some(ResetCause::ObjectOutOfRangeY)
    );
    assert_eq!(
        fires(Task::Overarmrightleft45, |s| s.object.x = s.goal.x + 0.39),
        None,
        "widened to 0.4"
    );
}

#[test]
fn hand_drift_rules() {
    let push = |v: &mut Vector, d: f32| v.x += d;
    assert_eq!(
        fires(Task::Overarm, |s| push(&mut s.roots[0], 0.11)),
        Some(ResetCause::ThrowerDrift)
    );
    assert_eq!(fires(Task::Overarm, |s| push(&mut s.roots[0], 0.09)), None);
    assert_eq!(
        fires(Task::Overarm, |s| push(&mut s.roots[1], 0.5)),
        None,
        "catcher check commented out"
    );
    assert_eq!(
        fires(Task::Underarm, |s| push(&mut s.roots[1], 0.21)),
        Some(ResetCause::CatcherDrift)
    );
    assert_eq!(
        fires(Task::Under2Overarm, |s| push(&mut s.roots[0], 0.39)),
        None
    );
    assert_eq!(
        fires(Task::Under2Overarm, |s| push(&mut s.roots[0], 0.41)),
        Some(ResetCause::ThrowerDrift)
    );
    assert_eq!(
        fires(Task::Overarmout45, |s| push(&mut s.roots[1], 0.41)),
        Some(ResetCause::CatcherDrift)
    );
    // Abreast watches the palm body against (−0.3, −0.55, 0.5), not the root.
    assert_eq!(fires(Task::Abreast, |s| push(&mut s.roots[0], 0.5)), None);
    assert_eq!(
        fires(Task::Abreast, |s| s.palms[0] =
            Vector::new(-0.3, -0.55, 0.61)),
        Some(ResetCause::ThrowerDrift)
    );
    assert_eq!(
        fires(Task::Abreastin45, |s| s.palms[0] =
            Vector::new(-0.3, -0.66, 0.5)),
        Some(ResetCause::ThrowerDrift)
    );
}

#[test]
fn under2overarm_low_near_goal_rule() {
    // Within 0.15 m of the goal in y and at or below 0.8 m: reset; above 0.8 m: no reset.
    let near = |z: f32| move |s: &mut ResetState| s.object = Vector::new(0.0, s.goal.y + 0.1, z);
    assert_eq!(
        fires(Task::Under2Overarm, near(0.75)),
        Some(ResetCause::LowNearGoal)
    );
    assert_eq!(fires(Task::Under2Overarm, near(0.85)), None);
    assert_eq!(
        fires(Task::Under2Overarm, |s| s.object =
            Vector::new(0.0, -0.6, 0.6)),
        None
    );
}
