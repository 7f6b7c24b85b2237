//! One-sided two-sample t-tests on AUC lists, for paper D's hypothesis
//! "full Δ0.07 > partial" (Section V, Tab. II): H₁: mean(a) − mean(b) > δ
//! against H₀: mean(a) − mean(b) = δ, with Welch's unequal-variance statistic
//! (Welch 1947, Welch–Satterthwaite degrees of freedom) or the pooled-variance
//! Student statistic.

use crate::task::classify::error::LearnerError;
use serde::{Deserialize, Serialize};

#[cfg(test)]
mod tests;

/// Which variance estimate the statistic uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Variance {
    /// Separate variances, Welch–Satterthwaite degrees of freedom.
    Welch,
    /// Pooled variance, n_a + n_b − 2 degrees of freedom (Student).
    Pooled,
}

/// Result of [`one_sided_t_test`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TTestResult {
    /// t = (mean(a) − mean(b) − δ) / se.
    pub t: f64,
    /// Degrees of freedom (fractional for Welch).
    pub df: f64,
    /// One-sided p-value P(T ≥ t) under H₀; reject H₀ at level α when p < α.
    pub p_value: f64,
    /// mean(a) − mean(b).
    pub mean_difference: f64,
    /// Standard error of the difference.
    pub std_error: f64,
}

/// P(T ≥ t) for Student's t with `df` > 0 degrees of freedom, via the
/// regularised incomplete beta function.
pub fn student_t_sf(t: f64, df: f64) -> f64 {
    crate::special::beta::student_t_sf(t, df)
}

fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0),
    )
}

/// Tests H₁: mean(a) − mean(b) > δ. Each sample needs ≥ 2 finite values and the
/// standard error must be positive.
pub fn one_sided_t_test(
    a: &[f64],
    b: &[f64],
    delta: f64,
    variance: Variance,
) -> Result<TTestResult, LearnerError> {
    if a.len() < 2 || b.len() < 2 {
        return Err(LearnerError::Empty(
            "t-test needs at least two values per sample",
        ));
    }
    if a.iter().chain(b).any(|v| !v.is_finite()) || !delta.is_finite() {
        return Err(LearnerError::NotFinite("t-test input"));
    }
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (ma, va) = mean_var(a);
    let (mb, vb) = mean_var(b);
    let (se, df) = match variance {
        Variance::Welch => {
            let (qa, qb) = (va / na, vb / nb);
            let se2 = qa + qb;
            (
                se2.sqrt(),
                se2 * se2 / (qa * qa / (na - 1.0) + qb * qb / (nb - 1.0)),
            )
        }
        Variance::Pooled => {
            let df = na + nb - 2.0;
            let sp2 = ((na - 1.0) * va + (nb - 1.0) * vb) / df;
            ((sp2 * (1.0 / na + 1.0 / nb)).sqrt(), df)
        }
    };
    if se.is_nan() || se <= 0.0 {
        return Err(LearnerError::Degenerate(
            "both samples have zero variance".into(),
        ));
    }
    let t = (ma - mb - delta) / se;
    Ok(TTestResult {
        t,
        df,
        p_value: student_t_sf(t, df),
        mean_difference: ma - mb,
        std_error: se,
    })
}
