//! Small dense linear algebra for the shape features: a symmetric eigen-solver (cyclic Jacobi), principal component
//! analysis and k-means with a deterministic initialisation. Pure functions over `f64` rows.

/// Eigen-decomposition of a symmetric matrix (row-major `n × n`): eigenvalues in descending order and the matching
/// unit eigenvectors (`vectors[k]` belongs to `values[k]`). Each eigenvector's largest-magnitude entry is made
/// positive, so the result is deterministic.
pub fn symmetric_eigen(matrix: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = matrix.len();
    let mut a: Vec<Vec<f64>> = matrix.to_vec();
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i)
                    .map(|j| a[i][j] * a[i][j])
                    .sum::<f64>()
            })
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (mut row_p, mut row_q) = (a[p].clone(), a[q].clone());
                for ((xp, xq), (&apk, &aqk)) in row_p
                    .iter_mut()
                    .zip(row_q.iter_mut())
                    .zip(a[p].iter().zip(&a[q]))
                {
                    *xp = c * apk - s * aqk;
                    *xq = s * apk + c * aqk;
                }
                (a[p], a[q]) = (row_p, row_q);
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let values = order.iter().map(|&k| a[k][k]).collect();
    let vectors = order
        .iter()
        .map(|&k| {
            let mut e: Vec<f64> = (0..n).map(|i| v[i][k]).collect();
            let big = e
                .iter()
                .copied()
                .fold(0.0_f64, |m, x| if x.abs() > m.abs() { x } else { m });
            if big < 0.0 {
                e.iter_mut().for_each(|x| *x = -*x);
            }
            e
        })
        .collect();
    (values, vectors)
}

/// Mean and covariance (divided by `n`) of equally long rows.
pub fn mean_and_covariance(rows: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let d = rows.first().map_or(0, Vec::len);
    let n = rows.len().max(1) as f64;
    let mut mean = vec![0.0; d];
    for r in rows {
        mean.iter_mut().zip(r).for_each(|(m, x)| *m += x / n);
    }
    let mut cov = vec![vec![0.0; d]; d];
    for r in rows {
        for i in 0..d {
            for j in 0..d {
                cov[i][j] += (r[i] - mean[i]) * (r[j] - mean[j]) / n;
            }
        }
    }
    (mean, cov)
}

/// A fitted principal component analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// Mean of the fitting rows.
    pub mean: Vec<f64>,
    /// Principal directions (unit rows), largest variance first.
    pub components: Vec<Vec<f64>>,
    /// Variance along each component.
    pub variances: Vec<f64>,
    /// Total variance of the fitting rows (sum over all dimensions).
    pub total_variance: f64,
}

impl Pca {
    /// Fits `k` components on `rows` (all of the same length, at least 2 rows).
    pub fn fit(rows: &[Vec<f64>], k: usize) -> Result<Pca, String> {
        let d = rows.first().map_or(0, Vec::len);
        if rows.len() < 2 || rows.iter().any(|r| r.len() != d) || k == 0 || k > d {
            return Err(format!(
                "PCA needs >= 2 rows of equal length >= k (got {} rows, d = {d}, k = {k})",
                rows.len()
            ));
        }
        let (mean, cov) = mean_and_covariance(rows);
        let (values, vectors) = symmetric_eigen(&cov);
        Ok(Pca {
            mean,
            components: vectors.into_iter().take(k).collect(),
            variances: values.iter().take(k).map(|v| v.max(0.0)).collect(),
            total_variance: values.iter().map(|v| v.max(0.0)).sum(),
        })
    }

    /// Coordinates of `row` in the component basis.
    pub fn project(&self, row: &[f64]) -> Vec<f64> {
        self.components
            .iter()
            .map(|c| {
                c.iter()
                    .zip(row)
                    .zip(&self.mean)
                    .map(|((ci, x), m)| ci * (x - m))
                    .sum()
            })
            .collect()
    }

    /// Fraction of the total variance the kept components explain.
    pub fn explained_ratio(&self) -> f64 {
        if self.total_variance > 0.0 {
            self.variances.iter().sum::<f64>() / self.total_variance
        } else {
            0.0
        }
    }
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

fn nearest(p: &[f64], centres: &[Vec<f64>]) -> usize {
    (0..centres.len()).fold(0, |b, c| {
        if dist2(p, &centres[c]) < dist2(p, &centres[b]) {
            c
        } else {
            b
        }
    })
}

/// Farthest-point initialisation from `points[first]`: each next centre is the point farthest from those chosen.
fn farthest_point_init(points: &[Vec<f64>], first: usize, k: usize) -> Vec<Vec<f64>> {
    let mut centres = vec![points[first].clone()];
    while centres.len() < k {
        let gap = |p: &Vec<f64>| {
            centres
                .iter()
                .map(|c| dist2(p, c))
                .fold(f64::INFINITY, f64::min)
        };
        let next = (0..points.len()).fold(0, |b, i| {
            if gap(&points[i]) > gap(&points[b]) {
                i
            } else {
                b
            }
        });
        centres.push(points[next].clone());
    }
    centres
}

/// Lloyd iterations from `centres` until the labels stop changing. Returns labels, centres and the within-cluster
/// sum of squared distances.
fn lloyd(
    points: &[Vec<f64>],
    mut centres: Vec<Vec<f64>>,
    max_iter: usize,
) -> (Vec<usize>, Vec<Vec<f64>>, f64) {
    let mut labels = vec![usize::MAX; points.len()];
    for _ in 0..max_iter {
        let new: Vec<usize> = points.iter().map(|p| nearest(p, &centres)).collect();
        if new == labels {
            break;
        }
        labels = new;
        for (c, centre) in centres.iter_mut().enumerate() {
            let members: Vec<Vec<f64>> = points
                .iter()
                .zip(&labels)
                .filter(|(_, l)| **l == c)
                .map(|(p, _)| p.clone())
                .collect();
            if !members.is_empty() {
                *centre = mean_and_covariance(&members).0;
            }
        }
    }
    let sse = points
        .iter()
        .zip(&labels)
        .map(|(p, &l)| dist2(p, &centres[l]))
        .sum();
    (labels, centres, sse)
}

/// K-means (Lloyd) with deterministic restarts: one farthest-point initialisation from every point in turn, keeping
/// the clustering with the smallest within-cluster sum of squares (the first one on ties). Returns each point's
/// cluster and the centres. Meant for small sets (cost grows with the square of the number of points).
pub fn kmeans(points: &[Vec<f64>], k: usize, max_iter: usize) -> (Vec<usize>, Vec<Vec<f64>>) {
    if points.is_empty() || k == 0 {
        return (Vec::new(), Vec::new());
    }
    let k = k.min(points.len());
    let mut best: Option<(Vec<usize>, Vec<Vec<f64>>, f64)> = None;
    for first in 0..points.len() {
        let run = lloyd(points, farthest_point_init(points, first, k), max_iter);
        if best.as_ref().is_none_or(|b| run.2 < b.2 - 1e-12) {
            best = Some(run);
        }
    }
    best.map(|(l, c, _)| (l, c)).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_known_matrix() {
        // [[2,1],[1,2]] has eigenvalues 3 (1,1)/√2 and 1 (1,-1)/√2.
        let (vals, vecs) = symmetric_eigen(&[vec![2.0, 1.0], vec![1.0, 2.0]]);
        assert!((vals[0] - 3.0).abs() < 1e-12 && (vals[1] - 1.0).abs() < 1e-12);
        let r = std::f64::consts::FRAC_1_SQRT_2;
        assert!((vecs[0][0] - r).abs() < 1e-12 && (vecs[0][1] - r).abs() < 1e-12);
        assert!((vecs[1][0].abs() - r).abs() < 1e-12 && (vecs[1][0] + vecs[1][1]).abs() < 1e-12);
    }

    #[test]
    fn pca_recovers_a_line_in_3d() {
        // Points on the line t·(1, 2, 2)/3 plus a tiny orthogonal wiggle.
        let rows: Vec<Vec<f64>> = (0..21)
            .map(|i| {
                let t = f64::from(i) - 10.0;
                let w = if i % 2 == 0 { 0.01 } else { -0.01 };
                vec![
                    t / 3.0 + 2.0 * w / 3.0,
                    2.0 * t / 3.0 - 2.0 * w / 3.0 + 5.0,
                    2.0 * t / 3.0 + w / 3.0,
                ]
            })
            .collect();
        let pca = Pca::fit(&rows, 2).expect("fit");
        let c = &pca.components[0];
        assert!(
            (c[0] - 1.0 / 3.0).abs() < 1e-6
                && (c[1] - 2.0 / 3.0).abs() < 1e-6
                && (c[2] - 2.0 / 3.0).abs() < 1e-6
        );
        // Variance of t over -10..=10 is 110/3 (n-normalised: sum t²/21 = 770/21).
        assert!(
            (pca.variances[0] - 770.0 / 21.0).abs() < 1e-6,
            "{}",
            pca.variances[0]
        );
        assert!(pca.explained_ratio() > 0.999_999);
        let p = pca.project(&[1.0 / 3.0, 2.0 / 3.0 + 5.0, 2.0 / 3.0]);
        assert!((p[0] - 1.0).abs() < 1e-6, "{p:?}");
    }

    #[test]
    fn kmeans_separates_three_blobs_deterministically() {
        let mut pts = Vec::new();
        for (cx, cy) in [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)] {
            for d in [-0.5, 0.0, 0.5] {
                pts.push(vec![cx + d, cy - d]);
            }
        }
        let (labels, centres) = kmeans(&pts, 3, 100);
        for b in 0..3 {
            assert!(labels[3 * b] == labels[3 * b + 1] && labels[3 * b + 1] == labels[3 * b + 2]);
        }
        assert!(labels[0] != labels[3] && labels[3] != labels[6] && labels[0] != labels[6]);
        let c = &centres[labels[3]];
        assert!((c[0] - 10.0).abs() < 1e-12 && c[1].abs() < 1e-12);
        assert_eq!(kmeans(&pts, 3, 100).0, labels);
    }
}
