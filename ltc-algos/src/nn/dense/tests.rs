//! The dense engine against an f64 reference (finite-difference gradients) and against burn's `Mlp`.

use ltc_core::rng_for;
use rand_distr::{Distribution, StandardNormal};

use super::DenseMlp;
use crate::nn::{Activation, Mlp, cpu_device, from_rows, to_vec};

const ACTS: [Activation; 3] = [Activation::Tanh, Activation::Elu, Activation::Relu];

fn randn(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = rng_for(seed, "dense-test", 0);
    (0..n).map(|_| StandardNormal.sample(&mut rng)).collect()
}

/// Σ c ⊙ MLP(x), computed in f64 from `params` laid out as `DenseMlp::params`.
fn reference_loss(net: &DenseMlp, params: &[f64], x: &[f64], c: &[f32]) -> f64 {
    let s = net.sizes();
    let batch = x.len() / s[0];
    let mut h = x.to_vec();
    let mut off = 0;
    for l in 0..net.num_layers() {
        let (din, dout) = (s[l], s[l + 1]);
        let (w, b) = (&params[off..off + din * dout], &params[off + din * dout..]);
        off += din * dout + dout;
        let mut y = vec![0.0; batch * dout];
        for r in 0..batch {
            for o in 0..dout {
                let z: f64 = b[o]
                    + (0..din)
                        .map(|i| h[r * din + i] * w[i * dout + o])
                        .sum::<f64>();
                y[r * dout + o] = if l + 1 == net.num_layers() {
                    z
                } else {
                    match net.activation() {
                        Activation::Tanh => z.tanh(),
                        Activation::Elu => {
                            if z > 0.0 {
                                z
                            } else {
                                z.exp_m1()
                            }
                        }
                        Activation::Relu => z.max(0.0),
                    }
                };
            }
        }
        h = y;
    }
    h.iter().zip(c).map(|(y, &c)| y * f64::from(c)).sum()
}

#[test]
fn gradients_match_central_differences_for_every_activation() {
    for (k, act) in ACTS.into_iter().enumerate() {
        let mut net = DenseMlp::new(&[5, 7, 6, 3], act, 1.3, 0.7, &mut rng_for(k as u64, "w", 0));
        let bias = randn(net.params().len(), 10 + k as u64);
        let p: Vec<f32> = net
            .params()
            .iter()
            .zip(&bias)
            .map(|(w, b)| w + 0.1 * b)
            .collect();
        net.set_params(&p).expect("params");
        let batch = 4;
        let x = randn(batch * 5, 20 + k as u64);
        let c = randn(batch * 3, 30 + k as u64);
        net.forward_train(&x);
        let mut dx = Vec::new();
        net.zero_grad();
        net.backward(&c, Some(&mut dx));
        let p64: Vec<f64> = p.iter().map(|&v| f64::from(v)).collect();
        let x64: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
        let h = 1e-6;
        let fd = |pp: &[f64], xx: &[f64], i: usize, on_x: bool| {
            let (mut a, mut b) = ((pp.to_vec(), xx.to_vec()), (pp.to_vec(), xx.to_vec()));
            if on_x {
                a.1[i] += h;
                b.1[i] -= h;
            } else {
                a.0[i] += h;
                b.0[i] -= h;
            }
            (reference_loss(&net, &a.0, &a.1, &c) - reference_loss(&net, &b.0, &b.1, &c))
                / (2.0 * h)
        };
        for (i, &g) in net.grads().iter().enumerate() {
            let want = fd(&p64, &x64, i, false);
            assert!(
                (f64::from(g) - want).abs() < 1e-4 + 1e-3 * want.abs(),
                "{act:?} param {i}: {g} vs {want}"
            );
        }
        for (i, &g) in dx.iter().enumerate() {
            let want = fd(&p64, &x64, i, true);
            assert!(
                (f64::from(g) - want).abs() < 1e-4 + 1e-3 * want.abs(),
                "{act:?} input {i}"
            );
        }
        // Gradients accumulate until zeroed.
        let once = net.grads().to_vec();
        net.backward(&c, None);
        assert!(
            net.grads()
                .iter()
                .zip(&once)
                .all(|(g2, g1)| (g2 - 2.0 * g1).abs() < 1e-5)
        );
    }
}

#[test]
fn same_seed_gives_burns_weights_and_outputs() {
    let dev = cpu_device();
    for act in ACTS {
        let sizes = [3, 64, 64, 2];
        let burn = Mlp::new(
            &sizes,
            act,
            2f32.sqrt(),
            0.01,
            &mut rng_for(4, "init", 0),
            &dev,
        );
        let mut dense = DenseMlp::new(&sizes, act, 2f32.sqrt(), 0.01, &mut rng_for(4, "init", 0));
        for (l, layer) in burn.layers.iter().enumerate() {
            let w = to_vec(layer.weight.val()).expect("w");
            assert_eq!(w, dense.layer(l).0, "layer {l} weights");
        }
        // Non-zero biases so that the bias path is checked too.
        let mut p = dense.params().to_vec();
        let noise = randn(p.len(), 5);
        p.iter_mut().zip(noise).for_each(|(v, r)| *v += 0.05 * r);
        dense.set_params(&p).expect("params");
        let mut burn = burn;
        let s = dense.sizes().to_vec();
        for (l, layer) in burn.layers.iter_mut().enumerate() {
            let (w, b) = dense.layer(l);
            layer.weight = crate::nn::Param::from_tensor(from_rows(w, s[l], s[l + 1], &dev));
            layer.bias = Some(crate::nn::Param::from_tensor(crate::nn::vector(b, &dev)));
        }
        let x = randn(9 * 3, 6);
        let want = to_vec(burn.forward(from_rows(&x, 9, 3, &dev))).expect("burn");
        let got = dense.forward(&x).to_vec();
        let train = dense.forward_train(&x).to_vec();
        assert_eq!(got, train, "inference and training forward agree");
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-5, "{act:?}: {g} vs {w}");
        }
    }
}

#[test]
fn save_then_load_gives_identical_outputs() {
    let dir = std::env::temp_dir().join(format!("ltc-dense-io-{}", std::process::id()));
    let path = dir.join("mlp.safetensors");
    let mut a = DenseMlp::new(
        &[4, 16, 2],
        Activation::Elu,
        1.0,
        1.0,
        &mut rng_for(1, "w", 0),
    );
    a.save(&path).expect("save");
    let mut b = DenseMlp::zeros(&[4, 16, 2], Activation::Elu);
    b.load(&path).expect("load");
    let x = randn(8, 2);
    assert_eq!(a.forward(&x), b.forward(&x));
    let mut wrong = DenseMlp::zeros(&[4, 8, 2], Activation::Elu);
    assert!(wrong.load(&path).is_err(), "shape mismatch is an error");
    assert!(b.load(&dir.join("missing.safetensors")).is_err());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn large_batches_take_the_gemm_path_and_agree_with_small_ones() {
    let mut net = DenseMlp::new(
        &[64, 128, 64, 8],
        Activation::Tanh,
        1.0,
        1.0,
        &mut rng_for(2, "w", 0),
    );
    let x = randn(256 * 64, 3);
    let all = net.forward(&x).to_vec();
    let first = net.forward(&x[..2 * 64]).to_vec();
    for (a, b) in all[..16].iter().zip(&first) {
        assert!((a - b).abs() < 1e-5);
    }
}
