//! Chi-square distribution via the regularised incomplete gamma function:
//! `F(x; ν) = P(ν/2, x/2)`. `P` is evaluated by its power series for `x < a + 1` and `Q = 1 − P`
//! by its continued fraction (modified Lentz evaluation) otherwise, each where it converges
//! fast (the classic split, e.g. Press et al., "Numerical Recipes", Sec. 6.2).

/// Relative accuracy targeted by the series and the continued fraction.
const EPS: f64 = 1e-15;
/// Iteration cap; both expansions converge in O(√a) terms, far below this.
const MAX_ITER: usize = 10_000;
/// Guard against division by zero in Lentz's method.
const TINY: f64 = 1e-300;

/// Lanczos coefficients for g = 7, n = 9 (Godfrey's set), ~15-digit accuracy for x > 0.
const LANCZOS: [f64; 9] = [
    0.999_999_999_999_809_9,
    676.520_368_121_885_1,
    -1_259.139_216_722_402_8,
    771.323_428_777_653_1,
    -176.615_029_162_140_6,
    12.507_343_278_686_905,
    -0.138_571_095_265_720_12,
    9.984_369_578_019_572e-6,
    1.505_632_735_149_311_6e-7,
];

/// `ln Γ(x)` for `x > 0` (Lanczos approximation; reflection below 1/2).
pub fn ln_gamma(x: f64) -> f64 {
    if x < 0.5 {
        // Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let mut s = LANCZOS[0];
    for (i, c) in LANCZOS.iter().enumerate().skip(1) {
        s += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// Regularised lower incomplete gamma `P(a, x) = γ(a, x) / Γ(a)`, for `a > 0`, `x ≥ 0`.
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x < a + 1.0 {
        series_p(a, x)
    } else {
        1.0 - continued_fraction_q(a, x)
    }
}

/// Regularised upper incomplete gamma `Q(a, x) = 1 − P(a, x)`, accurate in the far tail.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        1.0
    } else if x < a + 1.0 {
        1.0 - series_p(a, x)
    } else {
        continued_fraction_q(a, x)
    }
}

/// `P(a, x) = e^{−x} x^a / Γ(a + 1) · Σ_n x^n / ((a + 1)…(a + n))`.
fn series_p(a: f64, x: f64) -> f64 {
    let mut term = 1.0 / a;
    let mut sum = term;
    let mut ap = a;
    for _ in 0..MAX_ITER {
        ap += 1.0;
        term *= x / ap;
        sum += term;
        if term.abs() < sum.abs() * EPS {
            break;
        }
    }
    (sum.ln() - x + a * x.ln() - ln_gamma(a)).exp().min(1.0)
}

/// `Q(a, x) = e^{−x} x^a / Γ(a) · 1 / (x + 1 − a − 1·(1 − a) / (x + 3 − a − 2·(2 − a) / …))`.
fn continued_fraction_q(a: f64, x: f64) -> f64 {
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..MAX_ITER {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < EPS {
            break;
        }
    }
    ((-x + a * x.ln() - ln_gamma(a)).exp() * h).clamp(0.0, 1.0)
}

/// Chi-square CDF with `df > 0` degrees of freedom.
pub fn chi2_cdf(x: f64, df: f64) -> f64 {
    gamma_p(0.5 * df, 0.5 * x)
}

/// Chi-square survival function `1 − F(x; df)`: the p-value of a statistic `x`.
pub fn chi2_sf(x: f64, df: f64) -> f64 {
    gamma_q(0.5 * df, 0.5 * x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_known_values() {
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-13);
        assert!((ln_gamma(1.0)).abs() < 1e-13 && (ln_gamma(2.0)).abs() < 1e-13);
        // Γ(0.1) = 9.513507698668732.
        assert!((ln_gamma(0.1) - 9.513_507_698_668_732f64.ln()).abs() < 1e-12);
        // ln Γ(100) = ln 99!.
        let ln99f: f64 = (1..100).map(|i| (i as f64).ln()).sum();
        assert!((ln_gamma(100.0) - ln99f).abs() < 1e-10);
    }

    #[test]
    fn chi2_critical_values() {
        // Standard table entries (upper 5 % and 1 % points).
        for (x, df, p) in [
            (3.841_458_820_694_124, 1.0, 0.95),
            (5.991_464_547_107_979, 2.0, 0.95),
            (7.814_727_903_251_178, 3.0, 0.95),
            (18.307_038_053_275_146, 10.0, 0.95),
            (6.634_896_601_021_214, 1.0, 0.99),
            (11.344_866_730_144_373, 3.0, 0.99),
            (124.342_113_404_682_4, 100.0, 0.95),
        ] {
            assert!(
                (chi2_cdf(x, df) - p).abs() < 1e-10,
                "cdf({x}, {df}) = {}",
                chi2_cdf(x, df)
            );
            assert!((chi2_sf(x, df) - (1.0 - p)).abs() < 1e-10);
        }
    }

    #[test]
    fn closed_forms_and_tails() {
        // df = 2: F(x) = 1 − e^{−x/2}; both branches (x < 3 and x ≥ 3) are exercised.
        for x in [0.1f64, 1.0, 2.9, 3.1, 10.0, 60.0] {
            let exact = (-0.5 * x).exp();
            assert!((chi2_sf(x, 2.0) - exact).abs() < 1e-14 * exact.max(1e-300) + 1e-16);
        }
        // P(1, x) = 1 − e^{−x}; far tail of Q keeps relative accuracy.
        assert!((gamma_p(1.0, 0.5) - (1.0 - (-0.5f64).exp())).abs() < 1e-15);
        let q = gamma_q(1.0, 200.0);
        assert!((q / (-200.0f64).exp() - 1.0).abs() < 1e-10);
        assert_eq!(chi2_sf(0.0, 3.0), 1.0);
        assert_eq!(chi2_cdf(-1.0, 3.0), 0.0);
    }
}
