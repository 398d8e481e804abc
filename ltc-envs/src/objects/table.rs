//! The 20 everyday objects: paper name, model folder of the pybullet-URDF-models collection, default split and the
//! collision-mesh bounding box measured in that collection (bidexhands-facts §8.2): its extents and where its centre
//! lies in the model's own frame (the fruits have their origin at the bottom).
//!
//! The URDF `<inertial><origin>` of all 20 models is `xyz="0 0 0"` (the link origin), so the table carries no
//! centre of mass: under `env.objects.origin = "model"` it is the model origin (`origin.rs`).
//!
//! The paper names only 7 of its 20 objects (apple, banana, poker, mug, pen, scissors, …); the 9/11 train/test split
//! below is **ours**, chosen so that every shape class has members on both sides.

use serde::{Deserialize, Serialize};

/// Which side of the train/test split an object is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Seen during (META) training.
    Train,
    /// Held out for zero-shot evaluation.
    Test,
}

impl Split {
    /// Lower-case name as written in configs (`train`, `test`).
    pub fn as_str(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
        }
    }
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One row of the object table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectSpec {
    /// Name as in the paper / the authors' code (`apple`, `pen`, …).
    pub name: &'static str,
    /// Folder name in `pybullet-urdf-models/models/`.
    pub model: &'static str,
    /// Default split (ours; see the module docs).
    pub default_split: Split,
    /// Collision-mesh bounding-box extents along x, y, z in millimetres (§8.2).
    pub extents_mm: [f32; 3],
    /// Centre of that bounding box in the model's frame (the URDF link frame), millimetres: measured from the
    /// vertices of `collision.obj` and rounded to 0.01 mm (§8.2 lists it rounded to 1 mm; apple (1, −3, 36)).
    /// The model origin lies at minus this from the centre.
    pub bbox_centre_mm: [f32; 3],
}

const fn spec(
    name: &'static str,
    model: &'static str,
    default_split: Split,
    extents_mm: [f32; 3],
    bbox_centre_mm: [f32; 3],
) -> ObjectSpec {
    ObjectSpec {
        name,
        model,
        default_split,
        extents_mm,
        bbox_centre_mm,
    }
}

/// All 20 objects, the training objects first, then the test objects.
pub const OBJECT_SPECS: [ObjectSpec; 20] = [
    spec(
        "apple",
        "plastic_apple",
        Split::Train,
        [77.0, 77.0, 73.0],
        [0.86, -3.50, 35.53],
    ),
    spec(
        "banana",
        "plastic_banana",
        Split::Train,
        [197.0, 75.0, 37.0],
        [-3.18, -14.53, 0.0],
    ),
    spec(
        "poker",
        "poker_1",
        Split::Train,
        [92.0, 61.0, 22.0],
        [0.0, -0.04, -0.01],
    ),
    spec(
        "pear",
        "plastic_pear",
        Split::Train,
        [67.0, 100.0, 66.0],
        [-33.31, 18.29, 32.53],
    ),
    spec(
        "peach",
        "plastic_peach",
        Split::Train,
        [63.0, 64.0, 59.0],
        [-14.51, 5.63, 28.61],
    ),
    spec(
        "mug",
        "mug",
        Split::Train,
        [118.0, 94.0, 82.0],
        [0.02, 0.97, 0.0],
    ),
    spec(
        "pie",
        "orion_pie",
        Split::Train,
        [119.0, 61.0, 97.0],
        [0.0, 0.39, 0.10],
    ),
    spec(
        "sugar",
        "suger_3",
        Split::Train,
        [38.0, 33.0, 92.0],
        [0.05, -0.04, 0.0],
    ),
    spec(
        "pen",
        "blue_marker",
        Split::Train,
        [145.0, 17.0, 17.0],
        [0.01, -0.05, -0.03],
    ),
    spec(
        "stapler",
        "stapler_1",
        Split::Test,
        [64.0, 29.0, 44.0],
        [-0.01, 0.18, 0.10],
    ),
    spec(
        "scissors",
        "scissors",
        Split::Test,
        [97.0, 202.0, 16.0],
        [10.22, 35.94, 7.28],
    ),
    spec(
        "washer",
        "blue_moon",
        Split::Test,
        [96.0, 57.0, 252.0],
        [-0.02, -0.18, 0.0],
    ),
    spec(
        "bowl",
        "bowl",
        Split::Test,
        [162.0, 161.0, 56.0],
        [0.0, -0.13, 0.05],
    ),
    spec(
        "strawberry",
        "plastic_strawberry",
        Split::Test,
        [46.0, 46.0, 46.0],
        [-1.0, 15.61, 22.62],
    ),
    spec(
        "lemon",
        "plastic_lemon",
        Split::Test,
        [61.0, 59.0, 54.0],
        [-10.58, 22.07, 26.33],
    ),
    spec(
        "orange",
        "plastic_orange",
        Split::Test,
        [66.0, 68.0, 66.0],
        [-6.48, -16.52, 32.01],
    ),
    spec(
        "cup",
        "blue_cup",
        Split::Test,
        [107.0, 82.0, 68.0],
        [12.08, 0.19, 3.50],
    ),
    spec(
        "plate",
        "blue_plate",
        Split::Test,
        [186.0, 186.0, 26.0],
        [-0.02, 0.11, 0.30],
    ),
    spec(
        "fork",
        "fork",
        Split::Test,
        [198.0, 28.0, 16.0],
        [0.06, 0.74, -0.15],
    ),
    spec(
        "remote",
        "remote_controller_1",
        Split::Test,
        [158.0, 50.0, 23.0],
        [0.0, 0.0, -0.06],
    ),
];

/// The row of the object called `name`, if it is one of the 20.
pub fn find_spec(name: &str) -> Option<&'static ObjectSpec> {
    OBJECT_SPECS.iter().find(|s| s.name == name)
}

/// The 20 paper names, comma-separated (for error messages).
pub fn known_names() -> String {
    OBJECT_SPECS
        .iter()
        .map(|s| s.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Paper names of the default split's objects, in table order.
pub fn default_names(split: Split) -> Vec<String> {
    OBJECT_SPECS
        .iter()
        .filter(|s| s.default_split == split)
        .map(|s| s.name.to_string())
        .collect()
}
