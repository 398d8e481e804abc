//! Matrix products on strided `f32` views: large shapes through the `gemm` crate (runtime-dispatched AVX-512/AVX2
//! kernels, on [`matmul_threads`] threads of the current rayon pool), small ones through plain loops compiled for
//! the best instruction set found at run time.
//!
//! Both paths are deterministic: the same inputs on the same CPU give the same bits, whatever the thread count
//! (`gemm` splits the output among threads, never the sum over the inner dimension; tested).

use std::sync::atomic::{AtomicUsize, Ordering};

use gemm::Parallelism;

static MATMUL_THREADS: AtomicUsize = AtomicUsize::new(1);

/// Lets `gemm` use up to `threads` threads of the current rayon pool for one large product (1, the default: one
/// thread). `gemm` keeps products below its own work threshold on one thread. The runner sets it from
/// `train.threads`, so the update uses the cores that step the envs.
pub fn set_matmul_threads(threads: usize) {
    MATMUL_THREADS.store(threads.max(1), Ordering::Relaxed);
}

/// The thread count set by [`set_matmul_threads`].
pub fn matmul_threads() -> usize {
    MATMUL_THREADS.load(Ordering::Relaxed)
}

/// A read-only strided matrix: element (i, j) is `data[i * rs + j * cs]`.
#[derive(Debug, Clone, Copy)]
pub struct MatRef<'a> {
    /// The elements.
    pub data: &'a [f32],
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Step between rows.
    pub rs: usize,
    /// Step between columns.
    pub cs: usize,
}

impl<'a> MatRef<'a> {
    /// A row-major `rows × cols` matrix.
    pub fn row_major(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self {
            data,
            rows,
            cols,
            rs: cols,
            cs: 1,
        }
    }

    /// The transpose (no copy).
    pub fn t(self) -> Self {
        Self {
            data: self.data,
            rows: self.cols,
            cols: self.rows,
            rs: self.cs,
            cs: self.rs,
        }
    }

    fn in_bounds(&self) -> bool {
        self.rows == 0
            || self.cols == 0
            || (self.rows - 1) * self.rs + (self.cols - 1) * self.cs < self.data.len()
    }

    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f32 {
        self.data[i * self.rs + j * self.cs]
    }
}

/// Products with at most this many multiply-adds use the plain loops. Measured with the `small_products` group of
/// `cargo bench -p ltc-algos --bench nn_update` (AVX-512 machine): `gemm` wins every PPO-on-Pendulum training shape
/// (64×64×64: 3.7 µs against 31 µs), the loops only the batch-4 inference shapes such as 4×3×64 (96 ns against 137 ns).
pub const SMALL_PRODUCT: usize = 1024;

/// Which implementation a product uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Loops up to [`SMALL_PRODUCT`] multiply-adds, `gemm` above.
    Auto,
    /// Always `gemm`.
    Gemm,
    /// Always the plain loops.
    Loops,
}

/// `dst = a · b` (or `dst += a · b` with `accumulate`), `dst` row-major `a.rows × b.cols`.
///
/// # Panics
/// If the shapes disagree or a view reaches past its slice (programming errors, not input errors).
pub fn matmul(dst: &mut [f32], a: MatRef<'_>, b: MatRef<'_>, accumulate: bool) {
    matmul_with(Kernel::Auto, dst, a, b, accumulate);
}

/// [`matmul`] with the implementation chosen by the caller (for benchmarks and tests).
pub fn matmul_with(
    kernel: Kernel,
    dst: &mut [f32],
    a: MatRef<'_>,
    b: MatRef<'_>,
    accumulate: bool,
) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert_eq!(b.rows, k, "matmul: inner dimensions {k} and {}", b.rows);
    assert_eq!(dst.len(), m * n, "matmul: destination length");
    assert!(a.in_bounds() && b.in_bounds(), "matmul: view out of bounds");
    let use_loops = match kernel {
        Kernel::Auto => m * n * k <= SMALL_PRODUCT,
        Kernel::Gemm => false,
        Kernel::Loops => true,
    };
    if use_loops {
        small(dst, a, b, accumulate);
    } else {
        let parallelism = match matmul_threads() {
            1 => Parallelism::None,
            n => Parallelism::Rayon(n),
        };
        large(dst, a, b, accumulate, parallelism);
    }
}

fn large(
    dst: &mut [f32],
    a: MatRef<'_>,
    b: MatRef<'_>,
    accumulate: bool,
    parallelism: Parallelism,
) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    if k == 0 {
        if !accumulate {
            dst.fill(0.0);
        }
        return;
    }
    let signed = |s: usize| isize::try_from(s).expect("stride fits isize");
    // SAFETY: `matmul` checked that `dst` holds exactly m × n elements (written row-major with strides n, 1) and
    // that every element (i, j) of `a` (m × k) and `b` (k × n) lies inside its slice; the slices do not overlap
    // because `dst` is borrowed mutably while `a` and `b` are shared borrows.
    #[allow(unsafe_code)]
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            signed(n),
            accumulate,
            a.data.as_ptr(),
            signed(a.cs),
            signed(a.rs),
            b.data.as_ptr(),
            signed(b.cs),
            signed(b.rs),
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

/// Plain loops: `dst` rows accumulate scaled rows of `b` when `b`'s rows are contiguous (vectorised over columns),
/// dot products when `a`'s rows and `b`'s columns are contiguous, else the textbook triple loop.
fn small(dst: &mut [f32], a: MatRef<'_>, b: MatRef<'_>, accumulate: bool) {
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || {
            if !accumulate {
                dst.fill(0.0);
            }
            let (k, n) = (a.cols, b.cols);
            if b.cs == 1 && n >= 8 {
                for (i, row) in dst.chunks_exact_mut(n).enumerate() {
                    for p in 0..k {
                        let s = a.at(i, p);
                        let brow = &b.data[p * b.rs..p * b.rs + n];
                        row.iter_mut().zip(brow).for_each(|(d, &x)| *d += s * x);
                    }
                }
            } else if a.cs == 1 && b.rs == 1 {
                for (i, row) in dst.chunks_exact_mut(n.max(1)).enumerate() {
                    let arow = &a.data[i * a.rs..i * a.rs + k];
                    for (j, d) in row.iter_mut().enumerate() {
                        *d += dot(arow, &b.data[j * b.cs..j * b.cs + k]);
                    }
                }
            } else {
                for (i, row) in dst.chunks_exact_mut(n.max(1)).enumerate() {
                    for (j, d) in row.iter_mut().enumerate() {
                        *d += (0..k).map(|p| a.at(i, p) * b.at(p, j)).sum::<f32>();
                    }
                }
            }
        },
    );
}

/// A dot product with 16 independent partial sums (so it vectorises without reassociating).
#[inline(always)]
fn dot(x: &[f32], y: &[f32]) -> f32 {
    let mut acc = [0.0f32; 16];
    let (xc, yc) = (x.chunks_exact(16), y.chunks_exact(16));
    let tail: f32 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (a, b) in xc.zip(yc) {
        for ((s, &p), &q) in acc.iter_mut().zip(a).zip(b) {
            *s += p * q;
        }
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: MatRef<'_>, b: MatRef<'_>) -> Vec<f32> {
        let mut out = vec![0.0; a.rows * b.cols];
        for i in 0..a.rows {
            for j in 0..b.cols {
                out[i * b.cols + j] = (0..a.cols).map(|p| a.at(i, p) * b.at(p, j)).sum();
            }
        }
        out
    }

    /// A `rows × cols` view of `data`, stored row-major as given or as its transpose.
    fn view(data: &[f32], rows: usize, cols: usize, transposed: bool) -> MatRef<'_> {
        if transposed {
            MatRef::row_major(data, cols, rows).t()
        } else {
            MatRef::row_major(data, rows, cols)
        }
    }

    #[test]
    fn threaded_gemm_gives_the_single_threaded_bits() {
        // The update's shapes: a minibatch of 576 through 424 → 256 (forward, input gradient, weight gradient).
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("a 2-thread pool");
        for (m, k, n) in [
            (576, 424, 256),
            (576, 256, 424),
            (424, 576, 256),
            (2304, 256, 128),
        ] {
            let xa: Vec<f32> = (0..m * k)
                .map(|i| ((i * 7919 % 1013) as f32).sin())
                .collect();
            let xb: Vec<f32> = (0..k * n)
                .map(|i| ((i * 104_729 % 997) as f32).cos())
                .collect();
            for (ta, tb) in [(false, false), (true, false), (false, true)] {
                let (a, b) = (view(&xa, m, k, ta), view(&xb, k, n, tb));
                let mut one = vec![0.5; m * n];
                large(&mut one, a, b, true, Parallelism::None);
                let mut two = vec![0.5; m * n];
                pool.install(|| large(&mut two, a, b, true, Parallelism::Rayon(2)));
                let same = one
                    .iter()
                    .zip(&two)
                    .all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "{m}x{k}x{n} {ta}{tb}: threads changed the bits");
            }
        }
    }

    #[test]
    fn both_paths_match_the_textbook_product_for_every_transpose() {
        for (m, k, n) in [(5, 3, 64), (64, 64, 1), (7, 20, 9), (96, 80, 70), (1, 3, 2)] {
            let xa: Vec<f32> = (0..m * k)
                .map(|i| ((i * 7 % 13) as f32 - 6.0) * 0.1)
                .collect();
            let xb: Vec<f32> = (0..k * n)
                .map(|i| ((i * 5 % 11) as f32 - 5.0) * 0.1)
                .collect();
            for (ta, tb) in [(false, false), (true, false), (false, true), (true, true)] {
                let (a, b) = (view(&xa, m, k, ta), view(&xb, k, n, tb));
                let want = naive(a, b);
                for kernel in [Kernel::Auto, Kernel::Gemm, Kernel::Loops] {
                    let mut got = vec![1.0; m * n];
                    matmul_with(kernel, &mut got, a, b, false);
                    let mut acc = vec![1.0; m * n];
                    matmul_with(kernel, &mut acc, a, b, true);
                    for i in 0..m * n {
                        assert!(
                            (got[i] - want[i]).abs() < 1e-4,
                            "{m}x{k}x{n} {ta}{tb} {kernel:?}: {i}"
                        );
                        assert!(
                            (acc[i] - want[i] - 1.0).abs() < 1e-4,
                            "accumulate {kernel:?} {i}"
                        );
                    }
                }
            }
        }
    }
}
