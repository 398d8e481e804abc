//! `DenseNet` against an f64 reference (central differences of every layer alone and of the whole LTC network),
//! BatchNorm's two modes, the unit norm after the L2 layer, the plain-MLP equivalence and the save/load round trip.

use ltc_core::rng_for;
use rand_distr::{Distribution, StandardNormal};

use super::{BN_EPS, DenseNet, L2_EPS, Layer, ltc_layers, mlp_layers};
use crate::nn::Activation;
use crate::nn::dense::DenseMlp;

fn randn(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = rng_for(seed, "net-test", 0);
    (0..n).map(|_| StandardNormal.sample(&mut rng)).collect()
}

/// The network's training-mode output (batch statistics) in f64, from `params` laid out as `DenseNet::params`.
fn reference_forward(net: &DenseNet, params: &[f64], x: &[f64]) -> Vec<f64> {
    let batch = x.len() / net.input_dim();
    let mut h = x.to_vec();
    let mut off = 0;
    for layer in net.layers() {
        let p = &params[off..off + layer.num_params()];
        off += layer.num_params();
        h = match *layer {
            Layer::Linear { input, output } => {
                let (w, b) = p.split_at(input * output);
                let mut y = vec![0.0; batch * output];
                for r in 0..batch {
                    for o in 0..output {
                        y[r * output + o] = b[o]
                            + (0..input)
                                .map(|i| h[r * input + i] * w[i * output + o])
                                .sum::<f64>();
                    }
                }
                y
            }
            Layer::BatchNorm { dim } => {
                let mut y = h.clone();
                for j in 0..dim {
                    let col = (0..batch).map(|r| h[r * dim + j]);
                    let mean = col.clone().sum::<f64>() / batch as f64;
                    let var = col.map(|v| (v - mean).powi(2)).sum::<f64>() / batch as f64;
                    for r in 0..batch {
                        let xh = (h[r * dim + j] - mean) / (var + BN_EPS).sqrt();
                        y[r * dim + j] = p[j] * xh + p[dim + j];
                    }
                }
                y
            }
            Layer::Act(Activation::Elu) => h
                .iter()
                .map(|&v| if v > 0.0 { v } else { v.exp_m1() })
                .collect(),
            Layer::Act(a) => panic!("the reference has no {a:?}"),
            Layer::L2Norm { dim } => h
                .chunks(dim)
                .flat_map(|row| {
                    let n = row.iter().map(|v| v * v).sum::<f64>().sqrt();
                    row.iter()
                        .map(|v| v / n.max(f64::from(L2_EPS)))
                        .collect::<Vec<_>>()
                })
                .collect(),
        };
    }
    h
}

/// Checks ∂(Σ c ⊙ net(x))/∂params and ∂/∂x of `net` in training mode against central differences of the f64
/// reference; returns the largest error relative to the tolerance (below 1 passes).
fn gradient_check(mut net: DenseNet, batch: usize, seed: u64) -> f64 {
    let noise = randn(net.params().len(), seed);
    let p: Vec<f32> = net
        .params()
        .iter()
        .zip(&noise)
        .map(|(w, n)| w + 0.1 * n)
        .collect();
    net.set_params(&p).expect("params");
    let x = randn(batch * net.input_dim(), seed + 1);
    let c = randn(batch * net.output_dim(), seed + 2);
    net.forward_train(&x);
    let mut dx = Vec::new();
    net.zero_grad();
    net.backward(&c, Some(&mut dx));
    let p64: Vec<f64> = p.iter().map(|&v| f64::from(v)).collect();
    let x64: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    let loss = |pp: &[f64], xx: &[f64]| -> f64 {
        let y = reference_forward(&net, pp, xx);
        y.iter().zip(&c).map(|(y, &c)| y * f64::from(c)).sum()
    };
    let h = 1e-6;
    let mut worst = 0.0f64;
    let mut check = |got: f32, plus: f64, minus: f64| {
        let want = (plus - minus) / (2.0 * h);
        let err = (f64::from(got) - want).abs() / (2e-4 + 2e-3 * want.abs());
        worst = worst.max(err);
    };
    for (i, &g) in net.grads().iter().enumerate() {
        let (mut a, mut b) = (p64.clone(), p64.clone());
        a[i] += h;
        b[i] -= h;
        check(g, loss(&a, &x64), loss(&b, &x64));
    }
    for (i, &g) in dx.iter().enumerate() {
        let (mut a, mut b) = (x64.clone(), x64.clone());
        a[i] += h;
        b[i] -= h;
        check(g, loss(&p64, &a), loss(&p64, &b));
    }
    worst
}

#[test]
fn every_layer_alone_and_the_ltc_network_match_central_differences() {
    let cases: Vec<(&str, DenseNet)> = vec![
        (
            "linear",
            DenseNet::from_layers(
                5,
                vec![Layer::Linear {
                    input: 5,
                    output: 3,
                }],
            ),
        ),
        (
            "batchnorm",
            DenseNet::from_layers(4, vec![Layer::BatchNorm { dim: 4 }]),
        ),
        (
            "elu",
            DenseNet::from_layers(4, vec![Layer::Act(Activation::Elu)]),
        ),
        (
            "l2norm",
            DenseNet::from_layers(4, vec![Layer::L2Norm { dim: 4 }]),
        ),
        (
            "ltc",
            DenseNet::ltc(5, &[7, 6, 4], 3, 0.7, &mut rng_for(1, "w", 0)),
        ),
    ];
    for (k, (name, net)) in cases.into_iter().enumerate() {
        let worst = gradient_check(net, 6, 10 * k as u64);
        assert!(worst < 1.0, "{name}: error {worst} of the tolerance");
    }
}

#[test]
fn gradients_accumulate_and_forward_batch_stats_leaves_the_kept_pass() {
    let mut net = DenseNet::ltc(4, &[8, 5], 2, 1.0, &mut rng_for(2, "w", 0));
    let (x, other) = (randn(6 * 4, 1), randn(9 * 4, 2));
    let c = randn(6 * 2, 3);
    let train = net.forward_train(&x).to_vec();
    let stats = net.buffers().to_vec();
    assert_eq!(
        net.forward_batch_stats(&x),
        train,
        "same bits as training mode"
    );
    net.forward_batch_stats(&other);
    net.forward(&other);
    assert_eq!(net.buffers(), stats, "neither moves the running statistics");
    net.zero_grad();
    net.backward(&c, None);
    let once = net.grads().to_vec();
    let mut fresh = DenseNet::ltc(4, &[8, 5], 2, 1.0, &mut rng_for(2, "w", 0));
    fresh.forward_train(&x);
    fresh.backward(&c, None);
    assert_eq!(fresh.grads(), once, "backward used the kept training pass");
    net.backward(&c, None);
    for (g2, g1) in net.grads().iter().zip(&once) {
        assert!((g2 - 2.0 * g1).abs() <= 1e-6 * g1.abs().max(1.0));
    }
}

#[test]
fn batchnorm_running_statistics_converge_and_evaluation_differs_by_the_unbiased_variance() {
    let (batch, dim) = (8, 3);
    let mut net = DenseNet::from_layers(dim, vec![Layer::BatchNorm { dim }]);
    net.set_params(&[1.5, 0.5, -2.0, 0.1, -0.3, 0.7])
        .expect("γ, β");
    let x: Vec<f32> = randn(batch * dim, 4)
        .iter()
        .enumerate()
        .map(|(i, v)| v * (1.0 + i as f32 % 3.0) + (i % 3) as f32)
        .collect();
    let mut train = Vec::new();
    for _ in 0..400 {
        train = net.forward_train(&x).to_vec();
    }
    let n = batch as f64;
    for j in 0..dim {
        let col: Vec<f64> = (0..batch).map(|r| f64::from(x[r * dim + j])).collect();
        let mean = col.iter().sum::<f64>() / n;
        let biased = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let (rm, rv) = (net.buffers()[j], net.buffers()[dim + j]);
        assert!((f64::from(rm) - mean).abs() < 1e-5, "running mean {j}");
        let unbiased = biased * n / (n - 1.0);
        assert!(
            (f64::from(rv) - unbiased).abs() < 1e-5 * unbiased,
            "running variance {j}"
        );
        // (eval − β) / (train − β) = √((σ²_biased + ε) / (σ²_unbiased + ε)) in every row.
        let ratio = ((biased + BN_EPS) / (unbiased + BN_EPS)).sqrt();
        let beta = f64::from(net.params()[dim + j]);
        let eval = net.forward(&x).to_vec();
        for r in 0..batch {
            let (e, t) = (f64::from(eval[r * dim + j]), f64::from(train[r * dim + j]));
            assert!(
                ((e - beta) - ratio * (t - beta)).abs() < 1e-5,
                "row {r} column {j}: {e} vs {t} · {ratio}"
            );
        }
        assert!(ratio < 0.97, "the two modes do differ ({ratio})");
    }
}

#[test]
fn rows_have_unit_norm_after_the_l2_layer() {
    let mut layers = ltc_layers(6, &[16, 12], 3);
    layers.pop();
    assert_eq!(layers.last(), Some(&Layer::L2Norm { dim: 12 }));
    let mut net = DenseNet::new(6, layers, 1.4, 1.0, &mut rng_for(3, "w", 0));
    let x = randn(10 * 6, 5);
    for out in [net.forward_train(&x).to_vec(), net.forward(&x).to_vec()] {
        for row in out.chunks(12) {
            let norm: f32 = row.iter().map(|v| v * v).sum::<f32>().sqrt();
            assert!((norm - 1.0).abs() < 1e-6, "{norm}");
        }
    }
}

#[test]
fn mlp_layers_give_the_dense_mlp_bit_for_bit() {
    let sizes = [5, 32, 16, 3];
    let mut mlp = DenseMlp::new(&sizes, Activation::Elu, 1.3, 0.2, &mut rng_for(4, "w", 0));
    let mut net = DenseNet::new(
        5,
        mlp_layers(&sizes, Activation::Elu),
        1.3,
        0.2,
        &mut rng_for(4, "w", 0),
    );
    assert_eq!(mlp.params(), net.params());
    let x = randn(7 * 5, 6);
    let c = randn(7 * 3, 7);
    assert_eq!(mlp.forward_train(&x), net.forward_train(&x));
    let (mut da, mut db) = (Vec::new(), Vec::new());
    mlp.backward(&c, Some(&mut da));
    net.backward(&c, Some(&mut db));
    assert_eq!(mlp.grads(), net.grads());
    assert_eq!(da, db);
}

#[test]
fn save_then_load_is_bit_identical_including_running_statistics() {
    let dir = std::env::temp_dir().join(format!("ltc-dense-net-io-{}", std::process::id()));
    let path = dir.join("net.safetensors");
    let mut a = DenseNet::ltc(4, &[16, 8], 2, 1.0, &mut rng_for(5, "w", 0));
    for s in 0..3 {
        a.forward_train(&randn(12 * 4, 10 + s));
    }
    assert!(
        a.buffers().iter().any(|&v| v != 0.0 && v != 1.0),
        "stats moved"
    );
    a.save(&path).expect("save");
    let mut b = DenseNet::from_layers(4, ltc_layers(4, &[16, 8], 2));
    b.load(&path).expect("load");
    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.params()), bits(b.params()));
    assert_eq!(bits(a.buffers()), bits(b.buffers()));
    let x = randn(5 * 4, 20);
    assert_eq!(a.forward(&x), b.forward(&x));
    let mut wrong = DenseNet::from_layers(4, ltc_layers(4, &[16, 4], 2));
    assert!(wrong.load(&path).is_err(), "shape mismatch is an error");
    let plain = DenseMlp::new(
        &[4, 16, 8, 2],
        Activation::Elu,
        1.0,
        1.0,
        &mut rng_for(5, "w", 0),
    );
    plain.save(&path).expect("save plain");
    let before = bits(b.params());
    assert!(
        b.load(&path).is_err(),
        "a plain MLP file is not an LTC network"
    );
    assert_eq!(bits(b.params()), before, "a failed load changes nothing");
    let _ = std::fs::remove_dir_all(dir);
}
