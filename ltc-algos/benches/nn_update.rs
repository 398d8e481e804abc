//! Criterion benchmark, burn and the dense engine side by side: one update of the MLP 424-256-256-128-52 (ELU) at batch 4096, forward + backward + Adam,
//! and a PPO-on-Pendulum-sized update (3-64-64-1 at batch 64). Compare with `shared/peers/torch_mlp.py` run in the
//! same machine at the same time (`ltc-bench bench nn --peer-python ...` prints both side by side).

use criterion::{Criterion, criterion_group, criterion_main};
use ltc_algos::nn::dense::{Kernel, MatRef, matmul_with};
use ltc_algos::nn::{DenseBench, MlpBench};

fn nn_update(c: &mut Criterion) {
    let mut g = c.benchmark_group("nn_update");
    g.sample_size(10);
    let mut big = MlpBench::new(&[424, 256, 256, 128, 52], 4096);
    g.bench_function("mlp_424_256_256_128_52_batch_4096", |b| {
        b.iter(|| big.train_step())
    });
    let mut big_dense = DenseBench::new(&[424, 256, 256, 128, 52], 4096);
    g.bench_function("dense_424_256_256_128_52_batch_4096", |b| {
        b.iter(|| big_dense.train_step())
    });
    let mut small = MlpBench::new(&[3, 64, 64, 1], 64);
    g.bench_function("mlp_3_64_64_1_batch_64", |b| b.iter(|| small.train_step()));
    let mut small_dense = DenseBench::new(&[3, 64, 64, 1], 64);
    g.bench_function("dense_3_64_64_1_batch_64", |b| {
        b.iter(|| small_dense.train_step())
    });
    g.finish();
}

/// The PPO-on-Pendulum products (forward x·W, weight gradient xᵀ·d, input gradient d·Wᵀ) through `gemm` and
/// through the plain loops; `SMALL_PRODUCT` in `nn/dense/matmul.rs` follows from these numbers.
fn small_products(c: &mut Criterion) {
    let mut g = c.benchmark_group("small_products");
    for (batch, din, dout) in [
        (64, 3, 64),
        (64, 64, 64),
        (64, 64, 1),
        (4, 3, 64),
        (4, 64, 64),
        (4, 64, 1),
    ] {
        let x: Vec<f32> = (0..batch * din).map(|i| (i % 7) as f32 * 0.1).collect();
        let w: Vec<f32> = (0..din * dout).map(|i| (i % 5) as f32 * 0.1).collect();
        let d: Vec<f32> = (0..batch * dout).map(|i| (i % 3) as f32 * 0.1).collect();
        let (xm, wm, dm) = (
            MatRef::row_major(&x, batch, din),
            MatRef::row_major(&w, din, dout),
            MatRef::row_major(&d, batch, dout),
        );
        for kernel in [Kernel::Gemm, Kernel::Loops] {
            let name = format!("{batch}x{din}x{dout}_{kernel:?}");
            let mut y = vec![0.0; batch * dout];
            g.bench_function(format!("fwd_{name}"), |b| {
                b.iter(|| matmul_with(kernel, &mut y, xm, wm, false))
            });
            let mut gw = vec![0.0; din * dout];
            g.bench_function(format!("dw_{name}"), |b| {
                b.iter(|| matmul_with(kernel, &mut gw, xm.t(), dm, true))
            });
            let mut dx = vec![0.0; batch * din];
            g.bench_function(format!("dx_{name}"), |b| {
                b.iter(|| matmul_with(kernel, &mut dx, dm, wm.t(), false))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, nn_update, small_products);
criterion_main!(benches);
