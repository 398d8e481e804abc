//! Temporary (not committed): the tobj reader against the former hand-written one on every collision.obj.
use rapier3d::math::Vector;
use rapier3d::parry::shape::ConvexPolyhedron;

fn old_parse(text: &str) -> Vec<Vec<Vector>> {
    let mut vertices: Vec<Vector> = Vec::new();
    let mut pieces: Vec<Vec<usize>> = vec![Vec::new()];
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f32> = it.take(3).map(|s| s.parse().expect("f")).collect();
                vertices.push(Vector::new(c[0], c[1], c[2]));
            }
            Some("o" | "g") if pieces.last().is_some_and(|p| !p.is_empty()) => pieces.push(Vec::new()),
            Some("f") => {
                let cur = pieces.last_mut().expect("p");
                for tok in it {
                    let i: i64 = tok.split('/').next().expect("i").parse().expect("i");
                    let n = vertices.len() as i64;
                    cur.push(if i > 0 { i - 1 } else { n + i } as usize);
                }
            }
            _ => {}
        }
    }
    pieces.into_iter().filter(|p| !p.is_empty()).map(|mut p| { p.sort_unstable(); p.dedup(); p.into_iter().map(|i| vertices[i]).collect() }).collect()
}

#[test]
fn compare() {
    let root = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/objects/pybullet-urdf-models/models"));
    let (mut files, mut pieces, mut same_hull, mut same_set) = (0, 0, 0, 0);
    let mut report = String::new();
    for e in std::fs::read_dir(&root).expect("dir") {
        let p = e.expect("e").path().join("collision.obj");
        let Ok(text) = std::fs::read_to_string(&p) else { continue };
        files += 1;
        let a = old_parse(&text);
        let b = ltc_envs::objects::parse_obj_pieces(&text).expect("tobj");
        assert_eq!(a.len(), b.len(), "{}", p.display());
        for (x, y) in a.iter().zip(&b) {
            pieces += 1;
            let key = |v: &Vector| (v.x.to_bits(), v.y.to_bits(), v.z.to_bits());
            let (mut xs, mut ys): (Vec<_>, Vec<_>) = (x.iter().map(key).collect(), y.iter().map(key).collect());
            xs.sort_unstable(); ys.sort_unstable();
            if xs == ys { same_set += 1; }
            let hx = ConvexPolyhedron::from_convex_hull(x).map(|h| format!("{h:?}"));
            let hy = ConvexPolyhedron::from_convex_hull(y).map(|h| format!("{h:?}"));
            if hx == hy { same_hull += 1; } else if report.len() < 2000 {
                let (hx, hy) = (ConvexPolyhedron::from_convex_hull(x).expect("h"), ConvexPolyhedron::from_convex_hull(y).expect("h"));
                let (mut px, mut py): (Vec<_>, Vec<_>) = (hx.points().iter().map(key).collect(), hy.points().iter().map(key).collect());
                px.sort_unstable(); py.sort_unstable();
                report += &format!("{}: hull pts {} vs {}, same hull point set {}, faces {} vs {}\n", p.display(), hx.points().len(), hy.points().len(), px == py, hx.faces().len(), hy.faces().len());
            }
        }
    }
    eprintln!("files {files} pieces {pieces} same vertex set {same_set} identical hull {same_hull}\n{report}");
}
