//! Rounding to integers without the library call: `f64::floor` and `f64::ceil` compile to a
//! call into the math library on the baseline x86-64 target (the rounding instruction
//! needs SSE4.1), and the roller level rounds several phases per roller and evaluation
//! (engagement windows, mesh phases). These give the same result bit for bit (IEEE 754
//! floor and ceil, signed zeros included; tested against the library over a sweep and the
//! special values): truncation toward zero through an integer conversion, which is exact
//! below 2^52, corrected by one where it went the wrong way; from 2^52 on every f64 is an
//! integer already.

/// 2^52: every f64 of at least this magnitude is an integer.
const INTEGRAL: f64 = 4_503_599_627_370_496.0;

/// The largest integer not above `x` (bit for bit `x.floor()`).
#[inline(always)]
pub(crate) fn floor(x: f64) -> f64 {
    if x.abs() >= INTEGRAL || x.is_nan() {
        return x;
    }
    let t = x as i64 as f64;
    let r = if t > x { t - 1.0 } else { t };
    r.copysign(x)
}

/// The smallest integer not below `x` (bit for bit `x.ceil()`). No caller at the moment (the
/// engagement windows place their ridges without rounding since they take the window's
/// edges in whole pitches); kept, tested, beside [`floor`].
#[allow(dead_code)]
#[inline(always)]
pub(crate) fn ceil(x: f64) -> f64 {
    if x.abs() >= INTEGRAL || x.is_nan() {
        return x;
    }
    let t = x as i64 as f64;
    let r = if t < x { t + 1.0 } else { t };
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn floor_and_ceil_are_the_library_bit_for_bit() {
        let mut xs = vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            0.5,
            -0.5,
            1.0,
            -1.0,
            INTEGRAL,
            -INTEGRAL,
            INTEGRAL.next_down(),
            -INTEGRAL.next_down(),
            INTEGRAL.next_down() - 0.5,
            2.0 * INTEGRAL,
            9.3e18,
            -9.3e18,
            1e300,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        // Integers and their neighbours, and a sweep over many magnitudes.
        for k in -1000..1000 {
            let k = k as f64;
            xs.extend([k, k.next_up(), k.next_down(), k + 0.5]);
        }
        let mut x = 1.234e-20;
        while x < 1e20 {
            xs.extend([x, -x, x * 0.999_999_9, -x * 1.000_000_1]);
            x *= 1.37;
        }
        for x in xs {
            assert!(
                same(floor(x), x.floor()),
                "floor({x:e}) = {} not {}",
                floor(x),
                x.floor()
            );
            assert!(
                same(ceil(x), x.ceil()),
                "ceil({x:e}) = {} not {}",
                ceil(x),
                x.ceil()
            );
        }
    }
}
