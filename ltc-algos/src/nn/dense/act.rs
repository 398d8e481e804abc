//! Element-wise kernels of the dense engine: bias + activation after a product, the activation's derivative in the
//! backward pass, and bias gradients. Compiled for the best instruction set found at run time (`pulp`), with a
//! branch-free `exp` so the loops vectorise.

use crate::nn::Activation;

/// `e^x` to about 2 ulp (Cephes' `expf`: x = n ln 2 + r, a degree-6 polynomial in r, 2ⁿ from the exponent bits);
/// inputs are clamped to [−87, 88], so the result is always finite and positive.
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 · 2²³: adding it rounds to an integer held in the low mantissa bits
    let x = x.clamp(-87.0, 88.0);
    let t = x * std::f32::consts::LOG2_E + MAGIC;
    let n = t - MAGIC;
    let ni = t.to_bits().wrapping_sub(MAGIC.to_bits()) as i32;
    let r = x - n * 0.693_359_4 - n * -2.121_944_4e-4;
    let mut p = 1.987_569_1e-4f32;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 0.166_666_65;
    p = p * r + 0.5;
    let y = p * r * r + r + 1.0;
    y * f32::from_bits(((ni + 127) as u32) << 23)
}

/// tanh x = 1 − 2 / (e^{2x} + 1) (absolute error below 1e-7).
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    1.0 - 2.0 / (exp(2.0 * x) + 1.0)
}

#[inline(always)]
fn apply(act: Activation, x: f32) -> f32 {
    match act {
        Activation::Tanh => tanh(x),
        Activation::Elu => {
            let e = exp(x) - 1.0;
            if x > 0.0 { x } else { e }
        }
        Activation::Relu => x.max(0.0),
    }
}

/// The derivative at the pre-activation, written in terms of the activation's output `y`.
#[inline(always)]
fn derivative(act: Activation, y: f32) -> f32 {
    match act {
        Activation::Tanh => 1.0 - y * y,
        Activation::Elu => {
            if y > 0.0 {
                1.0
            } else {
                y + 1.0
            }
        }
        Activation::Relu => {
            if y > 0.0 {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// Adds `bias` to every row of `y` (row-major, `bias.len()` columns), then applies `act` if given.
pub fn bias_act(y: &mut [f32], bias: &[f32], act: Option<Activation>) {
    let n = bias.len().max(1);
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || match act {
            None => y.chunks_exact_mut(n).for_each(|row| {
                row.iter_mut().zip(bias).for_each(|(v, &b)| *v += b);
            }),
            Some(act) => y.chunks_exact_mut(n).for_each(|row| {
                row.iter_mut()
                    .zip(bias)
                    .for_each(|(v, &b)| *v = apply(act, *v + b));
            }),
        },
    );
}

/// Applies `act` to every element of `y` in place.
pub fn activate(y: &mut [f32], act: Activation) {
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || y.iter_mut().for_each(|v| *v = apply(act, *v)),
    );
}

/// Multiplies the upstream gradient `d` by the activation's derivative, given the activation's output `y`.
pub fn act_backward(d: &mut [f32], y: &[f32], act: Activation) {
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || {
            d.iter_mut()
                .zip(y)
                .for_each(|(g, &v)| *g *= derivative(act, v));
        },
    );
}

/// Adds the column sums of `d` (row-major, `db.len()` columns) to `db`.
pub fn add_column_sums(db: &mut [f32], d: &[f32]) {
    let n = db.len().max(1);
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || {
            d.chunks_exact(n).for_each(|row| {
                db.iter_mut().zip(row).for_each(|(s, &v)| *s += v);
            });
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_and_tanh_match_libm() {
        for i in -2000..=2000 {
            let x = i as f32 * 0.01;
            let (e, t) = (exp(x), tanh(x));
            assert!(
                (e - x.exp()).abs() <= 3e-7 * x.exp(),
                "exp({x}) = {e} vs {}",
                x.exp()
            );
            assert!((t - x.tanh()).abs() < 2e-7, "tanh({x}) = {t}");
        }
        assert!(exp(-200.0) > 0.0 && exp(200.0).is_finite());
        assert_eq!(tanh(50.0), 1.0);
        assert_eq!(tanh(-50.0), -1.0);
    }

    #[test]
    fn bias_activation_and_derivative_on_hand_numbers() {
        let mut y = vec![0.5, -1.0, 2.0, 0.0];
        bias_act(&mut y, &[0.5, 0.0], Some(Activation::Relu));
        assert_eq!(y, [1.0, 0.0, 2.5, 0.0]);
        let mut d = vec![1.0; 4];
        act_backward(&mut d, &y, Activation::Relu);
        assert_eq!(d, [1.0, 0.0, 1.0, 0.0]);
        let mut db = vec![0.0; 2];
        add_column_sums(&mut db, &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(db, [4.0, 6.0]);
    }
}
