//! Sign and saturation functions with the conventions the sliding-mode terms need.

/// sgn with sgn(0) = 0 (`f64::signum(0.0)` is +1, which would make a converged sliding-mode
/// observer chatter forever).
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// sgn smoothed by a boundary layer of half-width `width` (linear inside); `width = 0` is sgn.
#[inline]
pub fn sat(x: f64, width: f64) -> f64 {
    if width > 0.0 {
        (x / width).clamp(-1.0, 1.0)
    } else {
        sgn(x)
    }
}

/// |x|^p · sgn(x), the signed power of the homogeneous differentiator.
#[inline]
pub fn signed_pow(x: f64, p: f64) -> f64 {
    let a = x.abs();
    let magnitude = if p == 0.5 {
        a.sqrt()
    } else if p == 0.25 {
        a.sqrt().sqrt()
    } else if p == 0.75 {
        a.sqrt() * a.sqrt().sqrt()
    } else if p == 1.0 / 3.0 {
        a.cbrt()
    } else if p == 2.0 / 3.0 {
        let c = a.cbrt();
        c * c
    } else {
        a.powf(p)
    };
    sgn(x) * magnitude
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sgn_of_zero_is_zero() {
        assert_eq!(sgn(0.0), 0.0);
        assert_eq!(sgn(-0.0), 0.0);
        assert_eq!(sgn(1e-300), 1.0);
        assert_eq!(sgn(-3.0), -1.0);
    }

    #[test]
    fn signed_pow_fast_paths_agree_with_powf() {
        for &p in &[0.25, 0.5, 0.75, 1.0 / 3.0, 2.0 / 3.0, 0.6] {
            for &x in &[-7.3, -1e-6, 0.0, 2e-9, 0.4, 1234.5] {
                let expected = sgn(x) * x.abs().powf(p);
                assert!(
                    (signed_pow(x, p) - expected).abs() <= 1e-12 * expected.abs().max(1.0),
                    "p {p} x {x}"
                );
            }
        }
    }

    #[test]
    fn sat_is_sgn_outside_the_layer() {
        assert_eq!(sat(0.5, 0.1), 1.0);
        assert_eq!(sat(-0.05, 0.1), -0.5);
        assert_eq!(sat(0.0, 0.0), 0.0);
    }
}
