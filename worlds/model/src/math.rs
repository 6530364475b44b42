//! `hypot` and `sqrt` that agree bit for bit with the `libm` crate's and run at hardware speed
//! inside wasm.
//!
//! The worlds take their transcendental functions from `libm`, not the platform, so native and
//! wasm builds agree. But on stable Rust `libm` computes `sqrt` in software on wasm32 (its
//! `f64.sqrt` path needs the unstable `wasm_numeric_instr` feature), where x86-64 gets `sqrtsd`:
//! in the world and relation components, `libm::hypot`'s closing square root and the software
//! square root's 128-bit multiplies were about a twentieth of a UCT decision.
//! `f64::sqrt` is IEEE 754's correctly rounded square root on every target (`sqrtsd`,
//! `f64.sqrt`), so it is the same function as `libm::sqrt`; [`hypot`] is `libm::hypot` (musl's
//! algorithm) line for line around it. The tests check both against `libm` bit for bit.
//!
//! Where a world needs both the sine and the cosine of an angle it calls `libm::sincos`: one
//! argument reduction instead of two, and the same kernels, so the same bits as `libm::sin` and
//! `libm::cos` (the tests check that too, since the worlds' trajectories depend on it).

/// `√x`, correctly rounded: the same bits as `libm::sqrt`, in one instruction on every target.
#[inline]
pub fn sqrt(x: f64) -> f64 {
    x.sqrt()
}

/// 2²⁷ + 1: Veltkamp's constant, which splits a double into two halves of 26 bits.
const SPLIT: f64 = 134_217_728.0 + 1.0;

/// `x²` as an unevaluated sum `hi + lo` (Dekker's exact product).
#[inline]
fn square(x: f64) -> (f64, f64) {
    let xc = x * SPLIT;
    let xh = x - xc + xc;
    let xl = x - xh;
    let hi = x * x;
    let lo = xh * xh - hi + 2. * xh * xl + xl * xl;
    (hi, lo)
}

/// `√(x² + y²)` without undue overflow or underflow: `libm::hypot`, bit for bit.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    let two_700 = f64::from_bits(0x6bb0_0000_0000_0000);
    let two_minus_700 = f64::from_bits(0x1430_0000_0000_0000);
    // |x| >= |y|.
    let (mut big, mut small) = (x.to_bits() & (u64::MAX >> 1), y.to_bits() & (u64::MAX >> 1));
    if big < small {
        std::mem::swap(&mut big, &mut small);
    }
    let (exponent_big, exponent_small) = ((big >> 52) as i64, (small >> 52) as i64);
    let (mut x, mut y) = (f64::from_bits(big), f64::from_bits(small));
    // hypot(inf, nan) is inf.
    if exponent_small == 0x7ff {
        return y;
    }
    if exponent_big == 0x7ff || small == 0 {
        return x;
    }
    // y is below x's last bit.
    if exponent_big - exponent_small > 64 {
        return x + y;
    }
    // Scaled so that the squares neither overflow nor lose their low halves.
    let mut scale = 1.;
    if exponent_big > 0x3ff + 510 {
        scale = two_700;
        x *= two_minus_700;
        y *= two_minus_700;
    } else if exponent_small < 0x3ff - 450 {
        scale = two_minus_700;
        x *= two_700;
        y *= two_700;
    }
    let (hx, lx) = square(x);
    let (hy, ly) = square(y);
    scale * sqrt(ly + lx + hy + hx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn special_values_match_libm() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 3.0,
            f64::from_bits(1),
            f64::MAX,
            -f64::MAX,
            1e300,
            1e-300,
            3.0,
            4.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &x in &values {
            assert!(same(sqrt(x), libm::sqrt(x)), "sqrt({x:e})");
            for &y in &values {
                assert!(same(hypot(x, y), libm::hypot(x, y)), "hypot({x:e}, {y:e})");
            }
            let (sin, cos) = libm::sincos(x);
            assert!(
                same(sin, libm::sin(x)) && same(cos, libm::cos(x)),
                "sincos({x:e})"
            );
        }
    }

    proptest! {
        #[test]
        fn hypot_matches_libm_on_any_doubles(x in any::<u64>(), y in any::<u64>()) {
            let (x, y) = (f64::from_bits(x), f64::from_bits(y));
            prop_assert!(same(hypot(x, y), libm::hypot(x, y)), "hypot({:e}, {:e})", x, y);
            prop_assert!(same(sqrt(x), libm::sqrt(x)), "sqrt({:e})", x);
        }

        #[test]
        fn sincos_is_sin_and_cos_on_any_doubles(x in any::<u64>()) {
            let x = f64::from_bits(x);
            let (sin, cos) = libm::sincos(x);
            prop_assert!(same(sin, libm::sin(x)) && same(cos, libm::cos(x)), "sincos({:e})", x);
        }

        #[test]
        fn sincos_is_sin_and_cos_at_world_angles(x in -20.0..20.0f64) {
            let (sin, cos) = libm::sincos(x);
            prop_assert!(same(sin, libm::sin(x)) && same(cos, libm::cos(x)), "sincos({})", x);
        }

        #[test]
        fn hypot_matches_libm_at_world_scales(x in -100.0..100.0f64, y in -100.0..100.0f64) {
            prop_assert!(same(hypot(x, y), libm::hypot(x, y)), "hypot({}, {})", x, y);
        }
    }
}
