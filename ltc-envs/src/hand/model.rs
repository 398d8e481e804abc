//! Loading a Shadow-style hand description (MJCF) with `rapier3d-mjcf` and checking its structure.
//!
//! The loaded [`HandModel`] is plain data (no rapier set is touched); [`Hand::insert`](super::Hand::insert)
//! clones it into a caller's world as many times as needed.

use std::path::{Path, PathBuf};

use rapier3d::dynamics::JointAxis;
use rapier3d::math::{Pose, Real, Vector};
use rapier3d_mjcf::mjcf_rs::Model;
use rapier3d_mjcf::mjcf_rs::extras::ActuatorKind;
use rapier3d_mjcf::{MjcfLoaderOptions, MjcfRobot};

use super::error::{HandError, HandResult};

/// The embedded default hand description (`ltc-envs/assets/shadow_hand.xml`).
pub const EMBEDDED_HAND_XML: &str = include_str!("../../assets/shadow_hand.xml");

/// Number of hinge joints of the hand (MJCF order = Bi-DexHands DOF order, bidexhands-facts §6.2).
pub const NUM_JOINTS: usize = 24;
/// Number of position actuators (= joint actions per hand, §6.3 order).
pub const NUM_ACTUATORS: usize = 20;
/// Number of fingertips (ff, mf, rf, lf, th).
pub const NUM_FINGERTIPS: usize = 5;
/// Body-name suffixes of the five distal links, in observation order.
pub const FINGERTIP_BODIES: [&str; NUM_FINGERTIPS] =
    ["ffdistal", "mfdistal", "rfdistal", "lfdistal", "thdistal"];
/// Site-name suffixes of the five fingertip sites, in observation order.
pub const FINGERTIP_SITES: [&str; NUM_FINGERTIPS] =
    ["S_fftip", "S_mftip", "S_rftip", "S_lftip", "S_thtip"];
/// Fingertip site offsets along the distal link's z axis used when a file has no tip sites (m).
const DEFAULT_TIP_OFFSETS: [Real; NUM_FINGERTIPS] = [0.026, 0.026, 0.026, 0.026, 0.0275];
const EMBEDDED_NAME: &str = "<embedded shadow_hand.xml>";

/// One position servo of the hand.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorSpec {
    /// Actuator name from the file (e.g. `robot0:A_FFJ3`).
    pub name: String,
    /// Index (0..24) of the driven joint in the hand's joint order.
    pub joint: usize,
    /// Position gain in N·m/rad.
    pub kp: Real,
    /// Velocity gain in N·m·s/rad (0 for MuJoCo `<position>`; joint damping acts instead).
    pub kv: Real,
    /// Largest torque magnitude in N·m.
    pub force_max: Real,
    /// Lower end of the target range in rad (the `ctrlrange`, or the joint range when absent).
    pub lower: Real,
    /// Upper end of the target range in rad.
    pub upper: Real,
    /// Targets are clamped to this range: `[lower, upper]`, narrowed where an exactly coupled distal joint would
    /// otherwise be driven past its own limit (J1 ≤ 1.571 / 1.1418 = 1.376 rad for the embedded hand).
    pub clamp: [Real; 2],
}

/// A hand description loaded and checked, ready to be inserted (any number of times) into rapier sets.
#[derive(Clone, Debug)]
pub struct HandModel {
    pub(crate) robot: MjcfRobot,
    pub(crate) source: PathBuf,
    /// `robot.joints` index of each of the 24 hinge joints, in hand joint order.
    pub(crate) joint_index: Vec<usize>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) joint_limits: Vec<[Real; 2]>,
    /// MJCF `frictionloss` (N·m) of each joint, applied only when `HandConfig::joint_frictionloss` is set.
    pub(crate) joint_frictionloss: Vec<Real>,
    pub(crate) actuators: Vec<ActuatorSpec>,
    /// `robot.bodies` index of the five distal links.
    pub(crate) distal_body: [usize; NUM_FINGERTIPS],
    /// Fingertip site positions in the distal link frames.
    pub(crate) tip_offset: [Vector; NUM_FINGERTIPS],
    /// `robot.bodies` index of the root (forearm).
    pub(crate) root_body: usize,
    /// Pose of the forearm frame in the hand's base (actor) frame, as written in the file (§6.0 mount transform).
    pub(crate) root_in_base: Pose,
}

impl HandModel {
    /// Loads the embedded Shadow-style hand.
    pub fn embedded() -> HandResult<Self> {
        Self::from_xml(EMBEDDED_HAND_XML, Path::new(EMBEDDED_NAME), Path::new("."))
    }

    /// Loads a hand from `path`, or the embedded one when `path` is `None`.
    pub fn load(path: Option<&Path>) -> HandResult<Self> {
        match path {
            None => Self::embedded(),
            Some(p) => {
                let xml = std::fs::read_to_string(p).map_err(|source| HandError::Read {
                    path: p.to_path_buf(),
                    source,
                })?;
                let base = p.parent().unwrap_or(Path::new("."));
                Self::from_xml(&xml, p, base)
            }
        }
    }

    /// Loads a hand from MJCF text; `source` names it in errors, `base_dir` resolves relative asset paths.
    pub fn from_xml(xml: &str, source: &Path, base_dir: &Path) -> HandResult<Self> {
        let load_error = |message: String| HandError::Load {
            path: source.to_path_buf(),
            message,
        };
        let mut model = Model::from_str(xml, base_dir).map_err(|e| load_error(format!("{e}")))?;
        // `frictionloss` is taken out before conversion and applied by `Hand::insert` when configured: the loader
        // would otherwise warn once per joint that its impulse-joint path cannot combine it with joint damping.
        let mut frictionloss_by_name = Vec::new();
        for entry in &mut model.bodies {
            for j in &mut entry.body.joints {
                if j.frictionloss > 0.0 {
                    frictionloss_by_name.push((j.name.clone(), j.frictionloss as Real));
                    j.frictionloss = 0.0;
                }
            }
        }
        let mut robot = MjcfRobot::from_model(&model, MjcfLoaderOptions::default(), base_dir);
        let structure = |message: String| HandError::Structure {
            path: source.to_path_buf(),
            message,
        };
        let hinge: Vec<usize> = (0..robot.joints.len())
            .filter(|&i| {
                robot.joints[i].name.is_some()
                    && robot.joints[i].joint.limits(JointAxis::AngX).is_some()
            })
            .collect();
        // A nested <include> loads empty without an error in rapier3d-mjcf 0.36: check the count.
        if hinge.len() != NUM_JOINTS {
            return Err(structure(format!(
                "expected {NUM_JOINTS} limited hinge joints, found {} (a nested <include> loads empty)",
                hinge.len()
            )));
        }
        let joint_names: Vec<String> = hinge
            .iter()
            .map(|&i| robot.joints[i].name.clone().unwrap_or_default())
            .collect();
        let joint_frictionloss: Vec<Real> = joint_names
            .iter()
            .map(|n| {
                let found = frictionloss_by_name
                    .iter()
                    .find(|(m, _)| m.as_deref() == Some(n.as_str()));
                found.map(|f| f.1).unwrap_or(0.0)
            })
            .collect();
        let joint_limits: Vec<[Real; 2]> = hinge
            .iter()
            .map(|&i| {
                robot.joints[i]
                    .joint
                    .limits(JointAxis::AngX)
                    .map(|l| [l.min, l.max])
                    .unwrap_or([0.0; 2])
            })
            .collect();
        let feasible = coupled_ranges(&mut robot, &hinge, &joint_limits);
        let actuators = actuator_specs(&robot, &hinge, &feasible).map_err(structure)?;
        let root_body = (1..robot.bodies.len())
            .find(|&b| !robot.joints.iter().any(|j| j.link2 == b))
            .ok_or_else(|| structure("no root body".into()))?;
        let (distal_body, tip_offset) = fingertips(&robot, &model).map_err(structure)?;
        let root_in_base = *robot.bodies[root_body].body.position();
        Ok(Self {
            robot,
            source: source.to_path_buf(),
            joint_index: hinge,
            joint_names,
            joint_limits,
            joint_frictionloss,
            actuators,
            distal_body,
            tip_offset,
            root_body,
            root_in_base,
        })
    }

    /// The file this model was loaded from (`<embedded shadow_hand.xml>` for the default).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The 24 joint names in hand joint order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// The 24 joint ranges `[lower, upper]` in rad.
    pub fn joint_limits(&self) -> &[[Real; 2]] {
        &self.joint_limits
    }

    /// The 20 actuators in action order.
    pub fn actuators(&self) -> &[ActuatorSpec] {
        &self.actuators
    }

    /// Fingertip site positions (m) in the five distal link frames.
    pub fn tip_offsets(&self) -> &[Vector; NUM_FINGERTIPS] {
        &self.tip_offset
    }

    /// Pose of the forearm (root) frame in the hand's base frame: the §6.0 mount transform
    /// (rotation Rx(90°)·Rz(180°), translation (0, 0, −0.01) m for the embedded hand).
    pub fn forearm_in_base(&self) -> Pose {
        self.root_in_base
    }

    /// Maps 20 actions to joint targets with [`actions_to_targets`].
    pub fn action_to_targets(&self, actions: &[Real]) -> HandResult<Vec<Real>> {
        actions_to_targets(&self.actuators, actions)
    }
}

impl ActuatorSpec {
    /// The target of action `a`: `a` clipped to [−1, 1], mapped to `lower + (a + 1)/2 · (upper − lower)` over the
    /// `ctrlrange`, then clamped to [`ActuatorSpec::clamp`].
    pub fn target_of(&self, a: Real) -> Real {
        let a = a.clamp(-1.0, 1.0);
        (self.lower + 0.5 * (a + 1.0) * (self.upper - self.lower))
            .clamp(self.clamp[0], self.clamp[1])
    }
}

/// The targets of 20 actions, one per actuator ([`ActuatorSpec::target_of`]); the one mapping used by
/// [`HandModel::action_to_targets`] and [`Hand::set_actions`](super::Hand::set_actions). A wrong count or a
/// non-finite action is an error.
pub fn actions_to_targets(actuators: &[ActuatorSpec], actions: &[Real]) -> HandResult<Vec<Real>> {
    if actions.len() != NUM_ACTUATORS || actuators.len() != NUM_ACTUATORS {
        return Err(HandError::Input(format!(
            "expected {NUM_ACTUATORS} actions for {NUM_ACTUATORS} actuators, got {} for {}",
            actions.len(),
            actuators.len()
        )));
    }
    if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
        return Err(HandError::Input(format!(
            "action {i} is {}; actions must be finite",
            actions[i]
        )));
    }
    Ok(actuators
        .iter()
        .zip(actions)
        .map(|(s, &a)| s.target_of(a))
        .collect())
}

/// The range of every joint such that the joints coupled to it (`q2 = coeff·q1 + offset`) stay inside their own
/// ranges; the rapier limits of the independent joints are narrowed to it.
fn coupled_ranges(robot: &mut MjcfRobot, hinge: &[usize], limits: &[[Real; 2]]) -> Vec<[Real; 2]> {
    let mut out = limits.to_vec();
    for c in robot
        .joint_couplings
        .iter()
        .filter(|c| c.active && c.coeff != 0.0)
    {
        let (Some(i1), Some(i2)) = (
            hinge.iter().position(|&h| h == c.joint1),
            hinge.iter().position(|&h| h == c.joint2),
        ) else {
            continue;
        };
        let [lo2, hi2] = limits[i2];
        let (a, b) = ((lo2 - c.offset) / c.coeff, (hi2 - c.offset) / c.coeff);
        out[i1] = [out[i1][0].max(a.min(b)), out[i1][1].min(a.max(b))];
    }
    for (i, &h) in hinge.iter().enumerate() {
        if out[i] != limits[i] {
            robot.joints[h].joint.set_limits(JointAxis::AngX, out[i]);
        }
    }
    out
}

fn actuator_specs(
    robot: &MjcfRobot,
    hinge: &[usize],
    feasible: &[[Real; 2]],
) -> Result<Vec<ActuatorSpec>, String> {
    let mut out = Vec::with_capacity(NUM_ACTUATORS);
    for binding in &robot.actuators {
        let a = &binding.actuator;
        let name = a.name.clone().unwrap_or_default();
        if a.kind != ActuatorKind::Position {
            return Err(format!("actuator {name:?} is not a <position> servo"));
        }
        let joint = binding
            .joint_index
            .and_then(|ji| hinge.iter().position(|&h| h == ji))
            .ok_or_else(|| format!("actuator {name:?} does not drive one of the hinge joints"))?;
        let [jl, ju] = feasible[joint];
        let [lower, upper] = a
            .ctrl_range
            .map(|r| [r[0] as Real, r[1] as Real])
            .unwrap_or([jl, ju]);
        out.push(ActuatorSpec {
            name,
            joint,
            kp: a.kp.unwrap_or(1.0) as Real,
            kv: a.kv.unwrap_or(0.0) as Real,
            force_max: a
                .force_range
                .map(|r| r[1].abs().max(r[0].abs()) as Real)
                .unwrap_or(Real::INFINITY),
            lower,
            upper,
            clamp: [lower.max(jl), upper.min(ju).max(lower.max(jl))],
        });
    }
    if out.len() != NUM_ACTUATORS {
        return Err(format!(
            "expected {NUM_ACTUATORS} position actuators, found {}",
            out.len()
        ));
    }
    Ok(out)
}

fn name_ends_with(name: &Option<String>, suffix: &str) -> bool {
    name.as_deref()
        .is_some_and(|n| n == suffix || n.ends_with(&format!(":{suffix}")))
}

/// Finds the five distal links and their tip sites (read from the parsed `mjcf-rs` model).
fn fingertips(
    robot: &MjcfRobot,
    model: &rapier3d_mjcf::mjcf_rs::Model,
) -> Result<([usize; NUM_FINGERTIPS], [Vector; NUM_FINGERTIPS]), String> {
    let mut bodies = [0usize; NUM_FINGERTIPS];
    let mut tips = [Vector::ZERO; NUM_FINGERTIPS];
    for k in 0..NUM_FINGERTIPS {
        let b = (1..robot.bodies.len())
            .find(|&b| {
                !robot.bodies[b].is_intermediate
                    && name_ends_with(&robot.bodies[b].name, FINGERTIP_BODIES[k])
            })
            .ok_or_else(|| format!("no body named *{}", FINGERTIP_BODIES[k]))?;
        bodies[k] = b;
        let site = (|| {
            model
                .bodies
                .get(robot.bodies[b].mjcf_body_id)?
                .body
                .sites
                .iter()
                .find(|s| name_ends_with(&s.name, FINGERTIP_SITES[k]))
                .map(|s| {
                    Vector::new(
                        s.pose.translation.x as Real,
                        s.pose.translation.y as Real,
                        s.pose.translation.z as Real,
                    )
                })
        })();
        tips[k] = site.unwrap_or(Vector::new(0.0, 0.0, DEFAULT_TIP_OFFSETS[k]));
    }
    Ok((bodies, tips))
}
