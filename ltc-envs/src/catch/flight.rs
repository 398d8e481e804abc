//! Which hands the object touches, the longest flight of an episode and where the catcher first met the object:
//! the measures behind `success_caught` and `catch_travel`, which tell a throw and a held catch from a hand-over
//! or a drop (the paper's return threshold cannot: an object passed from hand to hand near the goal, taken by a
//! catcher that reaches over to the thrower, or thrown near the goal and dropped late, earns what a catch earns).

use rapier3d::geometry::{ColliderHandle, ColliderSet, Group, NarrowPhase};
use rapier3d::math::Vector;

/// Whether any of `object` (the object's colliders) is in active contact with a collider of the thrower (collision
/// group member 0) and of the catcher (member 1), as the narrow phase holds it after the last physics step.
pub(super) fn object_touches(
    narrow_phase: &NarrowPhase,
    colliders: &ColliderSet,
    object: &[ColliderHandle],
) -> [bool; 2] {
    let mut touch = [false; 2];
    for &h in object {
        for pair in narrow_phase.contact_pairs_with(h) {
            if !pair.has_any_active_contact() {
                continue;
            }
            let other = if pair.collider1 == h {
                pair.collider2
            } else {
                pair.collider1
            };
            let Some(c) = colliders.get(other) else {
                continue;
            };
            let member = c.collision_groups().memberships;
            for (i, t) in touch.iter_mut().enumerate() {
                *t |= member.contains(Group::from_bits_truncate(1 << i));
            }
        }
    }
    touch
}

/// The flight record of one episode, updated once per control step with that step's contacts.
///
/// A flight is a run of consecutive control steps that end with the object touching neither hand, counted only
/// once the object has touched a hand in this episode (so an object dropped onto the thrower's palm at the start
/// does not fly). Contacts are read at the end of each control step, not at every physics substep. The record
/// also keeps the object's position at the episode's start and at its first contact with the catcher, and the
/// step of its latest contact with the catcher.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Flight {
    start: Vector,
    touched: bool,
    run: usize,
    longest: usize,
    last: [bool; 2],
    first_catch: Option<Vector>,
    /// Control steps recorded so far.
    steps: usize,
    /// The latest of them (1-based) in which the object touched the catcher.
    last_catch: Option<usize>,
}

impl Flight {
    /// An empty record for an episode whose object starts at `start`.
    pub(super) fn new(start: Vector) -> Self {
        Self {
            start,
            ..Self::default()
        }
    }

    /// Records one control step's contacts `[thrower, catcher]` and the object's position after the step.
    pub(super) fn record(&mut self, touch: [bool; 2], object_pos: Vector) {
        self.last = touch;
        self.steps += 1;
        if touch[1] {
            self.last_catch = Some(self.steps);
            if self.first_catch.is_none() {
                self.first_catch = Some(object_pos);
            }
        }
        if touch[0] || touch[1] {
            self.touched = true;
            self.run = 0;
        } else if self.touched {
            self.run += 1;
            self.longest = self.longest.max(self.run);
        }
    }

    /// The longest flight so far, in control steps.
    pub(super) fn longest(&self) -> usize {
        self.longest
    }

    /// The last recorded step's contacts `[thrower, catcher]`.
    pub(super) fn last(&self) -> [bool; 2] {
        self.last
    }

    /// The object's position at the end of the first control step in which it touched the catcher, if it has.
    pub(super) fn first_catch(&self) -> Option<Vector> {
        self.first_catch
    }

    /// Control steps since the object last touched the catcher (0 while it does), if it ever has.
    pub(super) fn since_catch(&self) -> Option<usize> {
        self.last_catch.map(|k| self.steps - k)
    }

    /// How far the object had come from its start when the catcher first touched it, if it has.
    pub(super) fn catch_travel(&self) -> Option<f32> {
        self.first_catch.map(|p| (p - self.start).length())
    }

    /// Whether an episode with this record, a return at the threshold (`by_return`) and `at_limit` (it ran to
    /// its time limit, no reset rule fired) counts as caught: a flight of at least `min_steps`, and at the last
    /// step the object on the catcher and off the thrower.
    pub(super) fn caught(&self, by_return: bool, at_limit: bool, min_steps: usize) -> bool {
        by_return && at_limit && self.longest >= min_steps && self.last == [false, true]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NONE: [bool; 2] = [false, false];
    const THROWER: [bool; 2] = [true, false];
    const CATCHER: [bool; 2] = [false, true];
    const BOTH: [bool; 2] = [true, true];

    /// Records `steps`, the object starting at x = -1 and at x = the step's index after each step.
    fn run(steps: &[[bool; 2]]) -> Flight {
        let mut f = Flight::new(Vector::new(-1.0, 0.0, 0.0));
        for (i, &s) in steps.iter().enumerate() {
            f.record(s, Vector::new(i as f32, 0.0, 0.0));
        }
        f
    }

    #[test]
    fn a_throw_flies_from_the_thrower_to_the_catcher() {
        let f = run(&[THROWER, THROWER, NONE, NONE, NONE, NONE, CATCHER, CATCHER]);
        assert_eq!(f.longest(), 4);
        assert_eq!(f.last(), CATCHER);
        assert!(f.caught(true, true, 3));
        assert!(f.caught(true, true, 4));
        assert!(!f.caught(true, true, 5), "the flight is shorter than asked");
        assert!(
            !f.caught(false, true, 3),
            "the return threshold is not reached"
        );
        assert!(!f.caught(true, false, 3), "a reset rule ended the episode");
    }

    #[test]
    fn a_hand_over_has_no_flight() {
        let f = run(&[THROWER, BOTH, BOTH, CATCHER, CATCHER]);
        assert_eq!(f.longest(), 0);
        assert!(!f.caught(true, true, 1));
    }

    #[test]
    fn the_fall_before_the_first_contact_is_not_a_flight() {
        let f = run(&[NONE, NONE, NONE, NONE, THROWER, NONE, CATCHER]);
        assert_eq!(f.longest(), 1);
    }

    #[test]
    fn an_object_back_on_the_thrower_at_the_end_is_not_caught() {
        let f = run(&[THROWER, NONE, NONE, NONE, BOTH]);
        assert_eq!(f.longest(), 3);
        assert!(!f.caught(true, true, 3));
    }

    #[test]
    fn an_object_touching_neither_hand_at_the_end_is_not_caught() {
        let f = run(&[THROWER, NONE, NONE, NONE, NONE]);
        assert_eq!(f.longest(), 4);
        assert!(!f.caught(true, true, 3));
    }

    #[test]
    fn the_first_catch_is_where_the_catcher_first_touched_the_object() {
        let f = run(&[THROWER, NONE, NONE, CATCHER, NONE, BOTH, CATCHER]);
        assert_eq!(f.first_catch(), Some(Vector::new(3.0, 0.0, 0.0)));
        assert_eq!(f.catch_travel(), Some(4.0));
        assert_eq!(f.since_catch(), Some(0));
        let f = run(&[THROWER, BOTH, CATCHER]);
        assert_eq!(f.first_catch(), Some(Vector::new(1.0, 0.0, 0.0)));
        assert_eq!(f.catch_travel(), Some(2.0));
        let f = run(&[THROWER, NONE, THROWER]);
        assert_eq!(f.first_catch(), None);
        assert_eq!(f.catch_travel(), None);
        assert_eq!(f.since_catch(), None);
    }

    #[test]
    fn an_object_bouncing_off_the_catcher_counts_the_steps_since_it_touched() {
        let f = run(&[THROWER, NONE, CATCHER, NONE, NONE]);
        assert_eq!(f.since_catch(), Some(2));
        let f = run(&[THROWER, NONE, CATCHER, NONE, CATCHER, THROWER]);
        assert_eq!(f.since_catch(), Some(1));
        assert_eq!(f.first_catch(), Some(Vector::new(2.0, 0.0, 0.0)));
    }

    #[test]
    fn the_longest_of_several_flights_counts() {
        let f = run(&[
            THROWER, NONE, NONE, CATCHER, NONE, NONE, NONE, NONE, CATCHER,
        ]);
        assert_eq!(f.longest(), 4);
    }
}
