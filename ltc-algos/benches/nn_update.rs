//! Criterion benchmark: one update of the MLP 424-256-256-128-52 (ELU) at batch 4096, forward + backward + Adam,
//! and a PPO-on-Pendulum-sized update (3-64-64-1 at batch 64). Compare with `shared/peers/torch_mlp.py` run in the
//! same session (`ltc-bench bench nn --peer-python ...` prints both side by side).

use criterion::{Criterion, criterion_group, criterion_main};
use ltc_algos::nn::MlpBench;

fn nn_update(c: &mut Criterion) {
    let mut g = c.benchmark_group("nn_update");
    g.sample_size(10);
    let mut big = MlpBench::new(&[424, 256, 256, 128, 52], 4096);
    g.bench_function("mlp_424_256_256_128_52_batch_4096", |b| {
        b.iter(|| big.train_step())
    });
    let mut small = MlpBench::new(&[3, 64, 64, 1], 64);
    g.bench_function("mlp_3_64_64_1_batch_64", |b| b.iter(|| small.train_step()));
    g.finish();
}

criterion_group!(benches, nn_update);
criterion_main!(benches);
