//! The scene as triangle meshes: every convex outline piece as its 3-D convex hull, the goal marker (a ball and an
//! axis triad), and a chequered floor at z = 0 (10 cm tiles) so depth and scale read.

use ltc_envs::catch::{Owner, SceneOutline};

use super::hull::{Face, convex_hull};

/// What a surface is, which sets its colour (and its OBJ material name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Material {
    /// Hand 0's links.
    Thrower,
    /// Hand 1's links.
    Catcher,
    /// The thrown object.
    Object,
    /// The goal ball, and the goal frame's x axis.
    GoalX,
    /// The goal frame's y axis.
    GoalY,
    /// The goal frame's z axis.
    GoalZ,
    /// Light floor tiles.
    FloorLight,
    /// Dark floor tiles.
    FloorDark,
    /// Shadows on the floor (the raster's only; straight down).
    Shadow,
}

impl Material {
    /// Every material, in a fixed order.
    pub const ALL: [Material; 9] = [
        Material::Thrower,
        Material::Catcher,
        Material::Object,
        Material::GoalX,
        Material::GoalY,
        Material::GoalZ,
        Material::FloorLight,
        Material::FloorDark,
        Material::Shadow,
    ];

    /// The unlit colour (sRGB bytes).
    pub fn colour(self) -> [u8; 3] {
        match self {
            Material::Thrower => [66, 110, 200],
            Material::Catcher => [232, 140, 40],
            Material::Object => [50, 175, 75],
            Material::GoalX => [215, 40, 40],
            Material::GoalY => [40, 160, 60],
            Material::GoalZ => [40, 70, 215],
            Material::FloorLight => [226, 224, 218],
            Material::FloorDark => [196, 194, 188],
            Material::Shadow => [150, 149, 146],
        }
    }

    /// Whether the surface lies on the floor, facing up (so it has one shade).
    pub fn on_floor(self) -> bool {
        matches!(
            self,
            Material::FloorLight | Material::FloorDark | Material::Shadow
        )
    }

    /// The name (OBJ `usemtl`).
    pub fn name(self) -> &'static str {
        match self {
            Material::Thrower => "thrower",
            Material::Catcher => "catcher",
            Material::Object => "object",
            Material::GoalX => "goal_x",
            Material::GoalY => "goal_y",
            Material::GoalZ => "goal_z",
            Material::FloorLight => "floor_light",
            Material::FloorDark => "floor_dark",
            Material::Shadow => "shadow",
        }
    }
}

/// One closed (or, for the floor, flat) surface: points and outward-facing triangles into them.
#[derive(Debug, Clone)]
pub struct Part {
    /// Colour of the whole part.
    pub material: Material,
    /// Vertices, world metres.
    pub points: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub faces: Vec<Face>,
}

impl Part {
    /// The corners of each triangle.
    pub fn triangles(&self) -> impl Iterator<Item = [[f32; 3]; 3]> + '_ {
        self.faces.iter().map(|f| f.map(|i| self.points[i]))
    }
}

/// Turns scenes into parts. The pieces of one episode move rigidly, so the hull of piece `k` is computed once and
/// its triangles reused for later scenes whose piece `k` has as many points (a rigid motion keeps the hull's faces).
#[derive(Default)]
pub struct Mesher {
    cache: Vec<(usize, Option<Vec<Face>>)>,
    /// Pieces without volume (all points on a plane): nothing to draw; counted for the command's log.
    pub flat_pieces: usize,
}

impl Mesher {
    /// The hands, the object and the goal marker of `scene`.
    pub fn parts(&mut self, scene: &SceneOutline) -> Vec<Part> {
        let mut out = Vec::with_capacity(scene.pieces.len() + 4);
        for (k, piece) in scene.pieces.iter().enumerate() {
            let n = piece.points.len();
            if self.cache.get(k).is_none_or(|(m, _)| *m != n) {
                let hull = convex_hull(&piece.points);
                if hull.is_none() {
                    self.flat_pieces += 1;
                }
                self.cache.truncate(k);
                self.cache.push((n, hull));
            }
            if let Some(faces) = &self.cache[k].1 {
                let material = match piece.owner {
                    Owner::Thrower => Material::Thrower,
                    Owner::Catcher => Material::Catcher,
                    Owner::Object => Material::Object,
                };
                out.push(Part {
                    material,
                    points: piece.points.clone(),
                    faces: faces.clone(),
                });
            }
        }
        out.extend(goal_marker(scene.goal_pos, scene.goal_axes));
        out
    }
}

/// A convex part from its points (a marker shape; always solid).
fn solid(material: Material, points: Vec<[f32; 3]>) -> Option<Part> {
    let faces = convex_hull(&points)?;
    Some(Part {
        material,
        points,
        faces,
    })
}

/// The goal: a 1.2 cm ball and its frame's axes as 6 cm bars (x, y, z: red, green, blue).
fn goal_marker(pos: [f32; 3], axes: [[f32; 3]; 3]) -> Vec<Part> {
    let r = 0.012;
    let mut ball = Vec::new();
    for i in 0..=6 {
        let (st, ct) = (i as f32 * std::f32::consts::PI / 6.0).sin_cos();
        for j in 0..10 {
            let (sp, cp) = (j as f32 * std::f32::consts::TAU / 10.0).sin_cos();
            ball.push([pos[0] + r * st * cp, pos[1] + r * st * sp, pos[2] + r * ct]);
        }
    }
    let mut out: Vec<Part> = solid(Material::GoalX, ball).into_iter().collect();
    let (len, half) = (0.06, 0.0025);
    for (a, material) in [Material::GoalX, Material::GoalY, Material::GoalZ]
        .into_iter()
        .enumerate()
    {
        let (u, v) = (axes[(a + 1) % 3], axes[(a + 2) % 3]);
        let corners = (0..8)
            .map(|k| {
                let t = if k & 1 == 0 { 0.0 } else { len };
                let s = if k & 2 == 0 { -half } else { half };
                let w = if k & 4 == 0 { -half } else { half };
                [0, 1, 2].map(|c| pos[c] + t * axes[a][c] + s * u[c] + w * v[c])
            })
            .collect();
        out.extend(solid(material, corners));
    }
    out
}

/// Floor tiles (metres).
pub const TILE: f32 = 0.1;

/// A chequered floor at z = 0 covering `lo`–`hi` in x and y (grown to whole tiles): one part per tile colour,
/// triangles facing up.
pub fn floor(lo: [f32; 3], hi: [f32; 3]) -> [Part; 2] {
    let (i0, i1) = ((lo[0] / TILE).floor() as i32, (hi[0] / TILE).ceil() as i32);
    let (j0, j1) = ((lo[1] / TILE).floor() as i32, (hi[1] / TILE).ceil() as i32);
    let mut parts = [Material::FloorLight, Material::FloorDark].map(|material| Part {
        material,
        points: Vec::new(),
        faces: Vec::new(),
    });
    for i in i0..i1 {
        for j in j0..j1 {
            let part = &mut parts[(i + j).rem_euclid(2) as usize];
            let b = part.points.len();
            let (x, y) = (i as f32 * TILE, j as f32 * TILE);
            part.points.extend([
                [x, y, 0.0],
                [x + TILE, y, 0.0],
                [x + TILE, y + TILE, 0.0],
                [x, y + TILE, 0.0],
            ]);
            part.faces.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
        }
    }
    parts
}

/// The box around every part of every scene and the floor's reach: `(lo, hi)`, with z from 0 (the floor).
pub fn bounds<'a>(parts: impl IntoIterator<Item = &'a Part>) -> ([f32; 3], [f32; 3]) {
    let (mut lo, mut hi) = ([f32::MAX, f32::MAX, 0.0], [f32::MIN, f32::MIN, 0.0]);
    for p in parts.into_iter().flat_map(|p| &p.points) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltc_envs::catch::OutlinePiece;

    #[test]
    fn pieces_become_closed_meshes_and_hulls_are_reused_for_moved_pieces() {
        let cube: Vec<[f32; 3]> = (0..8)
            .map(|k| [k & 1, (k >> 1) & 1, (k >> 2) & 1].map(|b| 0.02 * b as f32 + 0.5))
            .collect();
        let scene = |shift: f32| SceneOutline {
            pieces: vec![OutlinePiece {
                owner: Owner::Object,
                points: cube.iter().map(|p| [p[0] + shift, p[1], p[2]]).collect(),
            }],
            object_pos: [0.5, 0.5, 0.5],
            goal_pos: [0.0, 0.0, 0.4],
            goal_axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
        let mut m = Mesher::default();
        let a = m.parts(&scene(0.0));
        let b = m.parts(&scene(0.1));
        // The object, the goal ball and three axis bars.
        assert_eq!(a.len(), 5);
        assert_eq!(a[0].material, Material::Object);
        assert_eq!(a[0].faces.len(), 12);
        assert_eq!(a[0].faces, b[0].faces);
        assert!((b[0].points[0][0] - a[0].points[0][0] - 0.1).abs() < 1e-6);
        assert_eq!(m.flat_pieces, 0);
        let (lo, hi) = bounds(&a);
        assert_eq!(lo[2], 0.0, "the floor is in the box");
        assert!(hi[0] >= 0.52 && hi[2] >= 0.52, "{hi:?}");
    }

    #[test]
    fn the_floor_alternates_tiles_and_faces_up() {
        let [light, dark] = floor([-0.15, -0.05, 0.0], [0.15, 0.25, 0.0]);
        // x tiles −2..2, y tiles −1..3: 16 tiles, half of each colour.
        assert_eq!(light.faces.len() + dark.faces.len(), 32);
        assert_eq!(light.faces.len(), dark.faces.len());
        for t in light.triangles().chain(dark.triangles()) {
            let (a, b) = (
                [0, 1].map(|k| t[1][k] - t[0][k]),
                [0, 1].map(|k| t[2][k] - t[0][k]),
            );
            assert!(
                a[0] * b[1] - a[1] * b[0] > 0.0,
                "a floor triangle faces down: {t:?}"
            );
        }
    }
}
