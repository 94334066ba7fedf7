//! Sine, cosine and arctangent of small arguments by their Taylor series, exact to rounding
//! where [`SMALL`] bounds the argument: the rotation arcs between keys a few milliseconds apart
//! and small layer offsets are evaluated without libm's range reduction. Must not hold state.

/// The largest |x| the series below are used for: their first dropped terms are below
/// 1e-18 relative there.
pub const SMALL: f64 = 0.1;

/// Taylor coefficients, lowest order first: sin x / x, cos x and atan x / x in powers of x².
const SIN: [f64; 6] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
];
const COS: [f64; 7] = [
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
];
const ATAN: [f64; 9] = [
    1.0,
    -1.0 / 3.0,
    1.0 / 5.0,
    -1.0 / 7.0,
    1.0 / 9.0,
    -1.0 / 11.0,
    1.0 / 13.0,
    -1.0 / 15.0,
    1.0 / 17.0,
];

/// The polynomial with coefficients `c` (lowest order first, at most 16) at `x2`, by Estrin's
/// scheme: pairs of terms, then pairs of pairs, so the multiplications do not wait on each
/// other as in Horner's rule.
#[inline(always)]
fn poly(c: &[f64], x2: f64) -> f64 {
    let mut t = [0.0; 8];
    let mut n = 0;
    for pair in c.chunks(2) {
        t[n] = pair[0] + pair.get(1).map_or(0.0, |&k| k * x2);
        n += 1;
    }
    let mut x = x2 * x2;
    while n > 1 {
        for j in 0..n / 2 {
            t[j] = t[2 * j] + t[2 * j + 1] * x;
        }
        if n % 2 == 1 {
            t[n / 2] = t[n - 1];
        }
        n = n.div_ceil(2);
        x *= x;
    }
    t[0]
}

/// `(sin x, cos x)`: the series for |x| <= [`SMALL`], else libm's.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // (NaN takes libm's way.)
    if x.is_nan() || x.abs() > SMALL {
        return x.sin_cos();
    }
    let x2 = x * x;
    (x * poly(&SIN, x2), poly(&COS, x2))
}

/// `(sin x / x, cos x)` from `x2` = x² <= [`SMALL`]², by the series (no square root needed).
#[inline]
pub fn sinc_cos_of_square(x2: f64) -> (f64, f64) {
    (poly(&SIN, x2), poly(&COS, x2))
}

/// `atan r / r` from `r2` = r² <= [`SMALL`]², by the series.
#[inline]
pub fn atanc_of_square(r2: f64) -> f64 {
    poly(&ATAN, r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within a couple of units in the last place of libm's values, across the range the
    /// series serve, and libm's own outside it.
    #[test]
    fn the_series_agree_with_libm_to_rounding() {
        let ulps = |a: f64, b: f64| (a - b).abs() / (f64::EPSILON * b.abs().max(1e-300));
        for i in -2000..=2000 {
            let x = SMALL * i as f64 / 2000.0;
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            assert!(x == 0.0 || ulps(s, ls) <= 2.0, "sin {x}: {s} vs {ls}");
            assert!(ulps(c, lc) <= 2.0, "cos {x}: {c} vs {lc}");
            let (a, la) = (x * atanc_of_square(x * x), x.atan());
            assert!(x == 0.0 || ulps(a, la) <= 2.0, "atan {x}: {a} vs {la}");
        }
        for x in [0.2, -1.5, 3.0, f64::NAN] {
            assert_eq!(sin_cos(x).0.to_bits(), x.sin().to_bits());
        }
        for x in [1e-9, 0.003, 0.05, SMALL] {
            let (sinc, cos) = sinc_cos_of_square(x * x);
            assert!(
                ulps(sinc * x, x.sin()) <= 2.0 && ulps(cos, x.cos()) <= 2.0,
                "{x}"
            );
            assert!(ulps(atanc_of_square(x * x) * x, x.atan()) <= 2.0, "{x}");
        }
    }
}
