//! `[objects]`: which objects, from which source, how they are randomized and disturbed.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use ltc_core::{ConfigError, check_range};
use serde::{Deserialize, Serialize};

use super::origin::{CentreOfMass, ObjectOrigin};
use super::table::{Split, default_names, find_spec, known_names};

/// Where the collision shapes come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ObjectSource {
    /// Built in code from the measured bounding boxes (works on a fresh machine with no files).
    #[default]
    Embedded,
    /// Loaded from a copy of the pybullet-URDF-models collection at `objects.dir`.
    Dir,
}

impl ObjectSource {
    /// Lower-case name as written in configs.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectSource::Embedded => "embedded",
            ObjectSource::Dir => "dir",
        }
    }
}

/// Which objects the environment uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SplitSelection {
    /// The training objects (`objects.train`).
    #[default]
    Train,
    /// The held-out objects (`objects.test`).
    Test,
    /// Both lists, training objects first.
    All,
}

impl SplitSelection {
    /// Whether an object of `split` is selected.
    pub fn contains(self, split: Split) -> bool {
        match self {
            SplitSelection::Train => split == Split::Train,
            SplitSelection::Test => split == Split::Test,
            SplitSelection::All => true,
        }
    }
}

/// How the principal moments of inertia of an instance are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InertiaMode {
    /// The authors' scheme (§7.5): each principal moment drawn independently from `principal_inertia`, products
    /// zero, whatever the mass and shape (a 10 g banana can get 70× its physical roll inertia).
    #[default]
    Authors,
    /// Physical: the shape's uniform-density inertia tensor scaled to the drawn mass and geometric scale.
    Shape,
}

/// How the object's mass and principal moments of inertia are chosen (bidexhands-facts §7.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MassDistribution {
    /// The authors' `Obj_attribute` (§7.5): drawn once per env and fixed for the whole run. Env `j` of a vector of
    /// `n` draws `g_j ~ N(0, 1)` for each of mass, Ixx, Iyy and Izz from the stream `"object_mass"`, `j` of the run
    /// seed (not the reset seed, so a resumed run keeps its masses), and gets
    /// `((g_j / max_k |g_k|) + 1)/2·(hi − lo) + lo` of that quantity's range, `max_k` over the `n` envs of its
    /// vector. The mass is rounded to 3 decimals (1 g) as the authors do; the moments are not rounded (our choice:
    /// 3 decimals would zero `[5e-5, 2e-4]` kg·m²). With one env `g / max|g| = ±1`: an endpoint of each range, as
    /// the authors' formula gives. Every vector (training, evaluation, each protocol row) draws its own.
    #[default]
    Authors,
    /// Drawn anew at every reset, uniformly in `mass` and in `principal_inertia` per axis, from the env's reset
    /// stream (the behaviour before this key existed; runs whose resolved config lacks it resume with it).
    Uniform,
}

/// `[objects.randomization]`: per-env physical randomization (ranges are inclusive; mass and inertia as
/// `mass_distribution` says, the rest drawn uniformly at every reset).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizationConfig {
    /// Object mass range in kg. The authors' range (§7.5): `[0.01, 0.1]`.
    pub mass: [f32; 2],
    /// Range of each principal moment of inertia in kg·m², drawn independently per axis with zero products of
    /// inertia (the authors' scheme, §7.5): `[5e-5, 2e-4]`.
    pub principal_inertia: [f32; 2],
    /// How mass and inertia are chosen in their ranges (bidexhands-facts §7.5): `authors` (default, the authors'
    /// `Obj_attribute`: once per env from the run seed, a normal draw mapped by the vector's largest `|g|`, fixed
    /// for the run) or `uniform` (the default before this key: uniformly at every reset).
    pub mass_distribution: MassDistribution,
    /// `authors` (default): inertias from `principal_inertia`; `shape`: the shape's own inertia at the drawn mass.
    pub inertia_mode: InertiaMode,
    /// Friction coefficient before scaling. 1.0 is assumed to be IsaacGym's default shape friction (the URDFs'
    /// pybullet `<contact>` value 0.3 is not read by IsaacGym).
    pub base_friction: f32,
    /// Friction multiplier range (Bi-DexHands object friction ×`[0.7, 1.3]`).
    pub friction_scale: [f32; 2],
    /// Uniform geometric scale multiplier range (Bi-DexHands object scale ×`[0.95, 1.05]`).
    pub scale: [f32; 2],
    /// Start-position noise in metres: each axis gets `U(-n, n)` (Bi-DexHands `resetPositionNoise`, 0.01).
    pub position_noise: f32,
    /// Random start orientation `Rx(u0·π)·Ry(u1·π)`, `u ~ U(-1, 1)` (§2.6); `false` keeps the identity.
    pub random_orientation: bool,
}

impl Default for RandomizationConfig {
    fn default() -> Self {
        Self {
            mass: [0.01, 0.1],
            principal_inertia: [5e-5, 2e-4],
            mass_distribution: MassDistribution::Authors,
            inertia_mode: InertiaMode::Authors,
            base_friction: 1.0,
            friction_scale: [0.7, 1.3],
            scale: [0.95, 1.05],
            position_noise: 0.01,
            random_orientation: true,
        }
    }
}

/// `[objects.disturbance]`: the paper's disturbance robustness test (appendix, "Challenge 2"; rebuttal, §7.6),
/// used at evaluation. Every magnitude is a half-width: each component gets `U(-m, m)`. The catch env applies it:
/// the hand terms move the hands' start poses once per episode (a physical change), the object and goal terms are
/// drawn for every observation and change the observed values only (never the physics, resets or reward). Its
/// draws come from the env's own `"disturbance"` stream, so switching it on leaves every other draw unchanged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceConfig {
    /// Switch the disturbance on (off by default; training never uses it).
    pub enabled: bool,
    /// Hand-pose rotation noise per axis, degrees (paper: 5).
    pub hand_rotation_deg: f32,
    /// Hand-distance change, metres (paper: 0.05).
    pub hand_distance_m: f32,
    /// Observed object-position noise per axis, metres (paper: 0.05).
    pub object_position_m: f32,
    /// Observed object-orientation noise per axis, degrees (paper: 20).
    pub object_orientation_deg: f32,
    /// Observed goal-position noise per axis, metres (paper: 0.05, "for the position and pose measurements of the
    /// object and target").
    pub goal_position_m: f32,
    /// Observed goal-orientation noise per axis, degrees (paper: 20).
    pub goal_orientation_deg: f32,
    /// Relative observed object-velocity noise: linear and angular velocity each × (1 + U(-f, f)) per axis
    /// (paper: 0.2).
    pub object_velocity_fraction: f32,
}

impl Default for DisturbanceConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            hand_rotation_deg: 5.0,
            hand_distance_m: 0.05,
            object_position_m: 0.05,
            object_orientation_deg: 20.0,
            goal_position_m: 0.05,
            goal_orientation_deg: 20.0,
            object_velocity_fraction: 0.2,
        }
    }
}

/// `[objects]`: the object catalog section of an experiment config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObjectsConfig {
    /// Shape source: `embedded` (default) or `dir`.
    pub source: ObjectSource,
    /// Folder of a copy of the pybullet-URDF-models collection (the folder holding `models/`, or `models/` itself);
    /// used when `source = "dir"`. A relative path is resolved against the config file's folder when the config
    /// loader calls [`ObjectsConfig::resolve_relative_to`] (`ltc-bench` does), otherwise against the current
    /// working directory.
    pub dir: PathBuf,
    /// Training objects (paper names). Default: the 9 training objects of `table.rs`.
    pub train: Vec<String>,
    /// Held-out test objects (paper names). Default: the 11 test objects of `table.rs`.
    pub test: Vec<String>,
    /// Which objects the environment uses: `train` (default), `test` or `all`.
    pub split: SplitSelection,
    /// Restrict to these objects of the selected split (evaluate one object alone); empty = the whole split.
    pub only: Vec<String>,
    /// Environments per object of a vector (training or evaluation): every selected object gets this many envs, in
    /// contiguous blocks in object order, and the vector must have exactly `selected objects × envs_per_object`
    /// envs (`train.num_envs`, `eval.num_envs`). Default 0: derived from the vector's size, which must then be at
    /// least the number of selected objects (blocks of `⌊n_envs/n_objects⌋` or one more). The paper: 256 (64 for
    /// Abreast).
    pub envs_per_object: usize,
    /// The object body's reference point (what the start pose sets, the observation reports and the reward and
    /// success distance measure) and its centre of mass: `model` (default: the model's own origin, the authors'
    /// IsaacGym actor root, centre of mass at the URDF `<inertial><origin>`, a start overlapping a hand moved out of
    /// it) or `bbox_centre` (the bounding-box centre and the shape's centroid, the env before this key). See
    /// [`ObjectOrigin`].
    pub origin: ObjectOrigin,
    /// Where the centre of mass sits: `urdf` (the URDF `<inertial><origin>`) or `shape` (the collision shape's
    /// uniform-density centroid); unset (the default), it follows `origin` (`model` → `urdf`, `bbox_centre` →
    /// `shape`), so runs written before the key resume unchanged. See [`CentreOfMass`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centre_of_mass: Option<CentreOfMass>,
    /// Surface points sampled per object for the shape feature.
    pub feature_points: usize,
    /// Seed of the surface-point sampling (the feature is a fixed prior, not a per-run quantity).
    pub feature_seed: u64,
    /// Physical randomization per env and reset.
    pub randomization: RandomizationConfig,
    /// Angular damping of the object body, 1/s. 0.5 is assumed to be IsaacGym's `AssetOptions.angular_damping`
    /// default; without it a light, curved object (banana at 10 g with the authors' inertia) rocks on a flat palm
    /// for many seconds in rapier, which has no rolling friction.
    pub angular_damping: f32,
    /// Linear damping of the object body, 1/s (IsaacGym default 0).
    pub linear_damping: f32,
    /// Observation disturbance for the robustness test (off by default).
    pub disturbance: DisturbanceConfig,
}

impl Default for ObjectsConfig {
    fn default() -> Self {
        Self {
            source: ObjectSource::Embedded,
            dir: PathBuf::new(),
            train: default_names(Split::Train),
            test: default_names(Split::Test),
            split: SplitSelection::Train,
            only: Vec::new(),
            envs_per_object: 0,
            origin: ObjectOrigin::Model,
            centre_of_mass: None,
            feature_points: 2048,
            feature_seed: 0,
            randomization: RandomizationConfig::default(),
            angular_damping: 0.5,
            linear_damping: 0.0,
            disturbance: DisturbanceConfig::default(),
        }
    }
}

fn check_names(key: &str, names: &[String], seen: &mut HashSet<String>) -> Result<(), ConfigError> {
    for n in names {
        if find_spec(n).is_none() {
            return Err(ConfigError::new(
                key,
                format!("unknown object `{n}`; allowed: {}", known_names()),
            ));
        }
        if !seen.insert(n.clone()) {
            return Err(ConfigError::new(
                key,
                format!("object `{n}` is listed twice (in `objects.train`/`objects.test`)"),
            ));
        }
    }
    Ok(())
}

fn check_interval(key: &str, r: [f32; 2], lo: f32, hi: f32) -> Result<(), ConfigError> {
    let ok = r[0].is_finite() && r[1].is_finite() && r[0] <= r[1] && r[0] >= lo && r[1] <= hi;
    if ok {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!(
                "is [{}, {}]; allowed: [lo, hi] with {lo} <= lo <= hi <= {hi}",
                r[0], r[1]
            ),
        ))
    }
}

impl RandomizationConfig {
    /// Checks that every range is ordered and physically sensible.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_interval("objects.randomization.mass", self.mass, 1e-4, 10.0)?;
        check_interval(
            "objects.randomization.principal_inertia",
            self.principal_inertia,
            1e-9,
            1.0,
        )?;
        check_range(
            "objects.randomization.base_friction",
            self.base_friction,
            0.0,
            10.0,
        )?;
        check_interval(
            "objects.randomization.friction_scale",
            self.friction_scale,
            0.0,
            10.0,
        )?;
        check_interval("objects.randomization.scale", self.scale, 0.1, 10.0)?;
        check_range(
            "objects.randomization.position_noise",
            self.position_noise,
            0.0,
            1.0,
        )
    }
}

impl DisturbanceConfig {
    /// Checks that every magnitude is non-negative and bounded.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_range(
            "objects.disturbance.hand_rotation_deg",
            self.hand_rotation_deg,
            0.0,
            180.0,
        )?;
        check_range(
            "objects.disturbance.hand_distance_m",
            self.hand_distance_m,
            0.0,
            1.0,
        )?;
        check_range(
            "objects.disturbance.object_position_m",
            self.object_position_m,
            0.0,
            1.0,
        )?;
        check_range(
            "objects.disturbance.object_orientation_deg",
            self.object_orientation_deg,
            0.0,
            180.0,
        )?;
        check_range(
            "objects.disturbance.goal_position_m",
            self.goal_position_m,
            0.0,
            1.0,
        )?;
        check_range(
            "objects.disturbance.goal_orientation_deg",
            self.goal_orientation_deg,
            0.0,
            180.0,
        )?;
        check_range(
            "objects.disturbance.object_velocity_fraction",
            self.object_velocity_fraction,
            0.0,
            1.0,
        )
    }
}

impl ObjectsConfig {
    /// Checks names, lists, counts and ranges; the error names the key and the allowed values.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut seen = HashSet::new();
        check_names("objects.train", &self.train, &mut seen)?;
        check_names("objects.test", &self.test, &mut seen)?;
        let selected = self.selected_names();
        if selected.is_empty() {
            return Err(ConfigError::new(
                "objects.split",
                format!(
                    "selects no object (split `{:?}` has an empty list); allowed: a split with objects",
                    self.split
                ),
            ));
        }
        for n in &self.only {
            if !self.split_names().contains(n) {
                return Err(ConfigError::new(
                    "objects.only",
                    format!(
                        "`{n}` is not in the selected split; allowed: {}",
                        self.split_names().join(", ")
                    ),
                ));
            }
        }
        if self.source == ObjectSource::Dir && self.dir.as_os_str().is_empty() {
            return Err(ConfigError::new(
                "objects.dir",
                "is empty but `objects.source = \"dir\"`; allowed: the path of a pybullet-URDF-models copy",
            ));
        }
        if self.train.len() < 2 {
            return Err(ConfigError::new(
                "objects.train",
                "has fewer than 2 objects; allowed: >= 2 (the shape-feature PCA is fitted on them)",
            ));
        }
        check_range("objects.envs_per_object", self.envs_per_object, 0, 65_536)?;
        check_range("objects.feature_points", self.feature_points, 64, 1_000_000)?;
        check_range("objects.angular_damping", self.angular_damping, 0.0, 100.0)?;
        check_range("objects.linear_damping", self.linear_damping, 0.0, 100.0)?;
        self.randomization.validate()?;
        self.disturbance.validate()
    }

    /// Checks that a vector of `num_envs` envs (its size set by the config key `size_key`, e.g. `train.num_envs`)
    /// gives every selected object at least one env, and exactly `envs_per_object` when that is set. The error
    /// names both keys and the allowed sizes.
    pub fn check_vector_size(&self, size_key: &str, num_envs: usize) -> Result<(), ConfigError> {
        let n = self.selected_names().len();
        let split = format!(
            "the {n} selected objects (split `{}`{})",
            self.split_names_label(),
            if self.only.is_empty() { "" } else { ", `only`" }
        );
        if self.envs_per_object > 0 {
            let want = n * self.envs_per_object;
            if num_envs != want {
                return Err(ConfigError::new(
                    size_key,
                    format!(
                        "is {num_envs}, but `env.objects.envs_per_object = {}` with {split} needs {want} envs; \
                         allowed: {size_key} = {want}, or change env.objects.envs_per_object (0 derives it)",
                        self.envs_per_object
                    ),
                ));
            }
        } else if num_envs < n {
            return Err(ConfigError::new(
                size_key,
                format!(
                    "is {num_envs}: too few envs for {split}, so some would never be used; allowed: at least {n} \
                     (a multiple of {n} gives every object the same number), or fewer objects via env.objects.only"
                ),
            ));
        }
        Ok(())
    }

    /// Position in the selection of the object env `index` of a vector of `num_envs` gets: `index /
    /// envs_per_object` when set, else contiguous balanced blocks `⌊index·n / num_envs⌋`. `None` when `index` is
    /// outside the vector or the selection is empty.
    pub fn selection_slot(&self, index: usize, num_envs: usize) -> Option<usize> {
        let n = self.selected_names().len();
        if index >= num_envs || n == 0 {
            return None;
        }
        let slot = index
            .checked_div(self.envs_per_object)
            .unwrap_or_else(|| index * n / num_envs);
        (slot < n).then_some(slot)
    }

    fn split_names_label(&self) -> &'static str {
        match self.split {
            SplitSelection::Train => "train",
            SplitSelection::Test => "test",
            SplitSelection::All => "all",
        }
    }

    /// Names of the selected split, before `only` (training objects first for `all`).
    pub fn split_names(&self) -> Vec<String> {
        match self.split {
            SplitSelection::Train => self.train.clone(),
            SplitSelection::Test => self.test.clone(),
            SplitSelection::All => self.train.iter().chain(&self.test).cloned().collect(),
        }
    }

    /// Names the environment uses: the selected split, restricted to `only` when it is non-empty.
    pub fn selected_names(&self) -> Vec<String> {
        let names = self.split_names();
        if self.only.is_empty() {
            names
        } else {
            names
                .into_iter()
                .filter(|n| self.only.contains(n))
                .collect()
        }
    }

    /// A dynamic rigid body with the configured damping, for one object instance (add the colliders of
    /// [`crate::objects::CatalogObject::colliders`]).
    pub fn body_builder(&self) -> rapier3d::dynamics::RigidBodyBuilder {
        rapier3d::dynamics::RigidBodyBuilder::dynamic()
            .angular_damping(self.angular_damping)
            .linear_damping(self.linear_damping)
    }

    /// Makes a relative `dir` absolute against `base` (the folder of the config file). Absolute paths are kept.
    pub fn resolve_relative_to(&mut self, base: &Path) {
        if !self.dir.as_os_str().is_empty() && self.dir.is_relative() {
            self.dir = base.join(&self.dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_matches_issue_split() {
        let c = ObjectsConfig::default();
        c.validate().expect("default valid");
        assert_eq!(c.train.len(), 9);
        assert_eq!(c.test.len(), 11);
        assert_eq!(c.train[0], "apple");
        assert_eq!(c.test[10], "remote");
    }

    #[test]
    fn unknown_object_lists_known_names() {
        let c = ObjectsConfig {
            train: vec!["apple".into(), "teapot".into()],
            ..Default::default()
        };
        let e = c.validate().expect_err("rejected");
        assert_eq!(e.key, "objects.train");
        assert!(
            e.message.contains("teapot") && e.message.contains("banana, poker"),
            "{e}"
        );
    }

    #[test]
    fn duplicates_and_bad_ranges_are_rejected() {
        let mut c = ObjectsConfig::default();
        c.test.push("apple".into());
        assert_eq!(c.validate().expect_err("dup").key, "objects.test");
        let mut c = ObjectsConfig::default();
        c.randomization.mass = [0.2, 0.1];
        assert_eq!(
            c.validate().expect_err("range").key,
            "objects.randomization.mass"
        );
        let c = ObjectsConfig {
            source: ObjectSource::Dir,
            ..Default::default()
        };
        assert_eq!(c.validate().expect_err("dir").key, "objects.dir");
    }

    #[test]
    fn disturbance_goal_position_is_validated_and_defaults_to_paper() {
        assert_eq!(DisturbanceConfig::default().goal_position_m, 0.05);
        let mut c = ObjectsConfig::default();
        c.disturbance.goal_position_m = -0.01;
        assert_eq!(
            c.validate().expect_err("negative").key,
            "objects.disturbance.goal_position_m"
        );
        c.disturbance.goal_position_m = 1.5;
        assert_eq!(
            c.validate().expect_err("too large").key,
            "objects.disturbance.goal_position_m"
        );
        let c: ObjectsConfig =
            toml::from_str("[disturbance]\nenabled = true\ngoal_position_m = 0.02").expect("parse");
        assert!(c.disturbance.enabled);
        assert_eq!(c.disturbance.goal_position_m, 0.02);
        assert_eq!(c.disturbance.object_position_m, 0.05);
    }

    #[test]
    fn toml_round_trip_and_unknown_keys() {
        let c: ObjectsConfig = toml::from_str(
            "split = \"test\"\nonly = [\"fork\"]\n[randomization]\nmass = [0.02, 0.05]",
        )
        .expect("parse");
        assert_eq!(c.selected_names(), vec!["fork".to_string()]);
        assert_eq!(c.randomization.mass, [0.02, 0.05]);
        assert_eq!(c.randomization.scale, [0.95, 1.05]);
        let e = toml::from_str::<ObjectsConfig>("[disturbance]\nenable = true")
            .expect_err("unknown")
            .to_string();
        assert!(e.contains("enable"), "{e}");
    }

    #[test]
    fn mass_distribution_defaults_to_authors_and_lists_its_values() {
        assert_eq!(
            RandomizationConfig::default().mass_distribution,
            MassDistribution::Authors
        );
        let c: ObjectsConfig =
            toml::from_str("[randomization]\nmass_distribution = \"uniform\"").expect("parse");
        assert_eq!(c.randomization.mass_distribution, MassDistribution::Uniform);
        let e = toml::from_str::<ObjectsConfig>("[randomization]\nmass_distribution = \"normal\"")
            .expect_err("unknown value")
            .to_string();
        assert!(
            e.contains("normal") && e.contains("authors") && e.contains("uniform"),
            "{e}"
        );
    }

    #[test]
    fn serialised_config_reads_back_equal() {
        let c = ObjectsConfig {
            source: ObjectSource::Dir,
            dir: "/x/y".into(),
            ..Default::default()
        };
        let text = toml::to_string(&c).expect("serialise");
        assert_eq!(toml::from_str::<ObjectsConfig>(&text).expect("parse"), c);
    }

    #[test]
    fn relative_dir_resolves_against_base() {
        let mut c = ObjectsConfig {
            dir: "objs".into(),
            ..Default::default()
        };
        c.resolve_relative_to(Path::new("/cfg"));
        assert_eq!(c.dir, PathBuf::from("/cfg/objs"));
    }
}
