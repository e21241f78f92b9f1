//! Gauss-Legendre rules on one step's interpolant, for the integrated quantities of a shot
//! (mean jet speed, refill volume, energy audit) computed by the observers.

/// 3-point nodes on [0, 1] and weights (exact for polynomials of degree 5).
pub const GL3: [(f64, f64); 3] =
    [(0.112_701_665_379_258_31, 5.0 / 18.0), (0.5, 8.0 / 18.0), (0.887_298_334_620_741_7, 5.0 / 18.0)];

/// 5-point nodes on [0, 1] and weights (exact for polynomials of degree 9: products of the
/// degree-4 DOPRI5 interpolant, such as R I^2, are integrated exactly).
pub const GL5: [(f64, f64); 5] = [
    (0.046_910_077_030_668_0, 0.118_463_442_528_094_5),
    (0.230_765_344_947_158_45, 0.239_314_335_249_683_2),
    (0.5, 0.284_444_444_444_444_4),
    (0.769_234_655_052_841_6, 0.239_314_335_249_683_2),
    (0.953_089_922_969_332, 0.118_463_442_528_094_5),
];

/// Integral of `f` over [a, b] with `rule` (nodes and weights on [0, 1]).
#[inline]
pub fn integrate(rule: &[(f64, f64)], a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let h = b - a;
    if h <= 0.0 {
        return 0.0;
    }
    rule.iter().map(|&(x, w)| w * f(a + x * h)).sum::<f64>() * h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_are_exact_to_their_degree() {
        for (rule, deg) in [(&GL3[..], 5), (&GL5[..], 9)] {
            for k in 0..=deg {
                let got = integrate(rule, 0.5, 2.0, |t| t.powi(k));
                let exact = (2f64.powi(k + 1) - 0.5f64.powi(k + 1)) / (k + 1) as f64;
                assert!((got - exact).abs() < 1e-13 * exact.abs().max(1.0), "degree {k}: {got} vs {exact}");
            }
        }
    }
}
