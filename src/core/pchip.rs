//! Fritsch–Carlson shape-preserving cubic Hermite slopes (the function of
//! `scipy.interpolate.PchipInterpolator`) and Hermite evaluation; owns only the maths.

/// Slopes `d_k` at every knot for the PCHIP interpolant through `(x_k, y_k)`.
///
/// `x` must be strictly increasing and as long as `y`. One knot: slope 0. Two knots:
/// the secant at both ends (linear interpolation), as scipy does.
pub fn slopes(x: &[f64], y: &[f64], out: &mut Vec<f64>) {
    debug_assert_eq!(x.len(), y.len());
    out.clear();
    out.extend((0..x.len()).map(|k| slope_at(x.len(), k, |i| x[i], |i| y[i])));
}

/// The PCHIP slope at knot `k` of `n` knots `(x(i), y(i))`. It depends only on the knots
/// `k-1 ..= k+1` (the ends on the first or last three), so an edit of some keys changes
/// only the slopes next to them.
#[inline]
pub fn slope_at(n: usize, k: usize, x: impl Fn(usize) -> f64, y: impl Fn(usize) -> f64) -> f64 {
    if n < 2 {
        return 0.0;
    }
    let h = |i: usize| x(i + 1) - x(i);
    let m = |i: usize| secant(y(i + 1) - y(i), 1.0 / h(i));
    if n == 2 {
        return m(0);
    }
    if k == 0 {
        return edge(h(0), h(1), m(0), m(1));
    }
    if k == n - 1 {
        return edge(h(n - 2), h(n - 3), m(n - 2), m(n - 3));
    }
    interior(h(k - 1), h(k), m(k - 1), m(k))
}

/// The secant `dy / h` from `dy` and the reciprocal of the gap (one division per gap, shared
/// by every axis).
#[inline]
pub fn secant(dy: f64, inv_h: f64) -> f64 {
    dy * inv_h
}

/// The slope at an interior knot from the gaps `h0`, `h1` and secants `m0`, `m1` on either
/// side: the weighted harmonic mean of the secants `(w1 + w2) / (w1 / m0 + w2 / m1)`, 0 at a
/// local extremum. Computed with one division as `(w1 + w2) m0 m1 / (w1 m1 + w2 m0)` (the
/// secants have one sign, so nothing cancels), and the three-division form where the products
/// would overflow.
#[inline]
pub fn interior(h0: f64, h1: f64, m0: f64, m1: f64) -> f64 {
    if m0 == 0.0 || m1 == 0.0 || m0.signum() != m1.signum() {
        0.0
    } else {
        let w1 = 2.0 * h1 + h0;
        let w2 = h1 + 2.0 * h0;
        let d = (w1 + w2) * (m0 * m1) / (w1 * m1 + w2 * m0);
        if d.is_finite() {
            d
        } else {
            (w1 + w2) / (w1 / m0 + w2 / m1)
        }
    }
}

/// scipy's one-sided three-point end slope, limited to keep the shape.
pub fn edge(h0: f64, h1: f64, m0: f64, m1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if sign(d) != sign(m0) {
        0.0
    } else if sign(m0) != sign(m1) && d.abs() > 3.0 * m0.abs() {
        3.0 * m0
    } else {
        d
    }
}

/// numpy's `sign`: -1, 0 or 1.
fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// The Hermite weights `(h00, h10, h01, h11)` for the local parameter `s` in `[0, 1]`.
#[inline]
pub fn hermite_weights(s: f64) -> [f64; 4] {
    let s2 = s * s;
    let s3 = s2 * s;
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ]
}

/// Smoothstep `3u² − 2u³` of `u` clamped to `[0, 1]` (the Hermite weight `h01`): 0 with zero
/// slope at 0, 1 with zero slope at 1. The fade of corrections that must start and end flat.
#[inline]
pub fn smoothstep(u: f64) -> f64 {
    hermite_weights(u.clamp(0.0, 1.0))[2]
}

/// Value of the cubic on `[x0, x0 + h]` with end values `y0, y1` and end slopes `d0, d1`.
#[inline]
pub fn hermite(s: f64, h: f64, y0: f64, y1: f64, d0: f64, d1: f64) -> f64 {
    let [a, b, c, d] = hermite_weights(s);
    a * y0 + b * h * d0 + c * y1 + d * h * d1
}

/// Derivative (per unit of x) of the same cubic.
#[inline]
pub fn hermite_derivative(s: f64, h: f64, y0: f64, y1: f64, d0: f64, d1: f64) -> f64 {
    let s2 = s * s;
    let a = 6.0 * s2 - 6.0 * s;
    let b = 3.0 * s2 - 4.0 * s + 1.0;
    let c = -6.0 * s2 + 6.0 * s;
    let d = 3.0 * s2 - 2.0 * s;
    (a * y0 + c * y1) / h + b * d0 + d * d1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values printed by `scipy.interpolate.PchipInterpolator(x, y)(xs)` (scipy 1.11).
    #[test]
    fn matches_scipy_on_a_known_case() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [0.0, 1.0, 4.0, 2.0, 2.0, 5.0];
        let mut d = Vec::new();
        slopes(&x, &y, &mut d);
        // scipy: interp.derivative()(x) == [0., 1.5, 0., 0., 0., 4.5]; see the derivation:
        // interior k=1: m=(1,3) -> harmonic mean 2*1*3/(1+3)=1.5 (equal h); k=2: sign change -> 0;
        // k=3: m=(-2,0) -> 0; k=4: m=(0,3) -> 0; ends: (3*1-3)/2=0 ; (3*3-0)/2=4.5.
        let want = [0.0, 1.5, 0.0, 0.0, 0.0, 4.5];
        for (a, b) in d.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{d:?}");
        }
        // The value at 0.5: h00(.5)*0 + h10*.. + h01(.5)*1 + h11(.5)*1*1.5 = 0.5 - 0.125*1.5
        let v = hermite(0.5, 1.0, 0.0, 1.0, d[0], d[1]);
        assert!((v - 0.3125).abs() < 1e-12);
    }

    #[test]
    fn end_slope_is_limited_on_a_sign_change() {
        // m0 = 1, m1 = -10 with h0 = h1 = 1: d = (3*1 + 10)/2 = 6.5 > 3 -> clipped to 3.
        assert_eq!(edge(1.0, 1.0, 1.0, -10.0), 3.0);
        // d of the wrong sign -> 0.
        assert_eq!(edge(1.0, 1.0, 1.0, 5.0), 0.0);
    }
}
