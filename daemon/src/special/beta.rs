//! The Student-t distribution: the regularised incomplete beta function (continued fraction evaluated by the modified Lentz
//! method, Lentz 1976 / Thompson & Barnett 1986) and the t survival function.

use super::gamma::ln_gamma;

/// Convergence threshold and "tiny" guard of Lentz's method.
const CF_EPS: f64 = 1e-15;
const CF_TINY: f64 = 1e-300;
/// Continued-fraction terms allowed; convergence needs O(√max(a, b)) terms,
/// so this covers degrees of freedom far beyond any realistic sample.
const CF_MAX_TERMS: usize = 100_000;

/// Continued fraction of I_x(a, b) (without its prefactor): with coefficients
/// d_{2m+1} = −(a+m)(a+b+m)x / ((a+2m)(a+2m+1)) and d_{2m} = m(b−m)x / ((a+2m−1)(a+2m)),
/// I_x(a, b) = x^a (1−x)^b / (a B(a, b)) · 1 / (1 + d₁ / (1 + d₂ / (1 + …))).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    // Modified Lentz for f = 1/(1 + d₁/(1 + d₂/(1 + …))): partial numerators
    // 1, d₁, d₂, … over denominators that are all 1.
    let guard = |v: f64| if v.abs() < CF_TINY { CF_TINY } else { v };
    let mut f = CF_TINY;
    let mut c = f;
    let mut dd = 0.0;
    for j in 0..CF_MAX_TERMS {
        let num = if j == 0 {
            1.0
        } else {
            let m = (j / 2) as f64;
            if j % 2 == 1 {
                -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0))
            } else {
                m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m))
            }
        };
        dd = 1.0 / guard(1.0 + num * dd);
        c = guard(1.0 + num / c);
        let delta = c * dd;
        f *= delta;
        if (delta - 1.0).abs() < CF_EPS {
            break;
        }
    }
    f
}

/// Regularised incomplete beta I_x(a, b) for a, b > 0, given x and y = 1 − x
/// separately so callers can pass a precise complement.
pub fn inc_beta(a: f64, b: f64, x: f64, y: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if y <= 0.0 {
        return 1.0;
    }
    let ln_front = a * x.ln() + b * y.ln() + ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b);
    let front = ln_front.exp();
    // The fraction converges fast below the mean-like split point; use symmetry above it.
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, y) / b
    }
}

/// P(T ≥ t) for Student's t with ν > 0 degrees of freedom:
/// for t ≥ 0 it is ½ I_{ν/(ν+t²)}(ν/2, ½), and 1 minus that for t < 0.
pub fn student_t_sf(t: f64, nu: f64) -> f64 {
    if t.is_nan() || nu.is_nan() || nu <= 0.0 {
        return f64::NAN;
    }
    if t.is_infinite() {
        return if t > 0.0 { 0.0 } else { 1.0 };
    }
    let t2 = t * t;
    let tail = 0.5 * inc_beta(nu / 2.0, 0.5, nu / (nu + t2), t2 / (nu + t2));
    if t >= 0.0 { tail } else { 1.0 - tail }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials_and_sqrt_pi() {
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-13);
        let mut fact = 1.0f64;
        for n in 1..25 {
            // Γ(n) = (n−1)!
            assert!(
                (ln_gamma(n as f64) - fact.ln()).abs() < 1e-12 * fact.ln().max(1.0),
                "n = {n}"
            );
            fact *= n as f64;
        }
    }

    #[test]
    fn incomplete_beta_closed_forms() {
        for &x in &[0.01, 0.2, 0.5, 0.77, 0.99] {
            let y = 1.0 - x;
            assert!((inc_beta(1.0, 1.0, x, y) - x).abs() < 1e-13);
            assert!((inc_beta(3.5, 1.0, x, y) - x.powf(3.5)).abs() < 1e-13);
            // I_x(2, 3) = 6x² − 8x³ + 3x⁴ (integrate 12 t (1−t)²).
            let p = 6.0 * x * x - 8.0 * x.powi(3) + 3.0 * x.powi(4);
            assert!((inc_beta(2.0, 3.0, x, y) - p).abs() < 1e-13);
            // Symmetry I_x(a, b) = 1 − I_{1−x}(b, a).
            let s = inc_beta(2.7, 0.6, x, y) + inc_beta(0.6, 2.7, y, x);
            assert!((s - 1.0).abs() < 1e-13);
        }
        assert_eq!(inc_beta(2.0, 2.0, 0.0, 1.0), 0.0);
        assert_eq!(inc_beta(2.0, 2.0, 1.0, 0.0), 1.0);
    }

    #[test]
    fn t_survival_known_values() {
        assert!((student_t_sf(2.0, 10.0) - 0.036_694_017_385_98).abs() < 1e-9);
        // Cauchy: P(T ≥ 1) = ¼.
        assert!((student_t_sf(1.0, 1.0) - 0.25).abs() < 1e-13);
        // ν = 2 closed form: ½ − t / (2 √(2 + t²)).
        for &t in &[-3.0, -0.4, 0.0, 0.7, 5.0, 40.0] {
            let exact = 0.5 - t / (2.0 * (2.0f64 + t * t).sqrt());
            assert!((student_t_sf(t, 2.0) - exact).abs() < 1e-12, "t = {t}");
        }
        // Large ν approaches the normal: 1 − Φ(1.959964) = 0.025, 1 − Φ(1) = 0.158655.
        assert!((student_t_sf(1.959_963_984_540_054, 1e7) - 0.025).abs() < 1e-7);
        assert!((student_t_sf(1.0, 1e7) - 0.158_655_253_931_457).abs() < 1e-7);
        assert_eq!(student_t_sf(f64::INFINITY, 3.0), 0.0);
        assert!(student_t_sf(1.0, 0.0).is_nan());
    }
}
