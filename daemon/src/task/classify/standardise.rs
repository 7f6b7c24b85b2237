//! Per-column standardisation (z-scores), fitted on training data and applied
//! unchanged to test data so that no test statistics leak into a model.

use crate::task::classify::error::LearnerError;
use serde::{Deserialize, Serialize};

/// Column means and standard deviations of a training table.
///
/// Columns whose training standard deviation is zero (constant columns) get a
/// scale of 1, so they map to `x - mean` (0 on the training data) instead of
/// dividing by zero; a constant column then carries no information in training
/// but stays finite at test time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardiser {
    mean: Vec<f64>,
    sd: Vec<f64>,
}

impl Standardiser {
    /// Fits means and sample standard deviations (divisor n − 1; n = 1 gives sd 1).
    pub fn fit(rows: &[Vec<f64>]) -> Result<Self, LearnerError> {
        let d = crate::task::classify::error::check_table(rows, rows.len())?;
        let n = rows.len() as f64;
        let mut mean = vec![0.0; d];
        for row in rows {
            for (m, v) in mean.iter_mut().zip(row) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut var = vec![0.0; d];
        for row in rows {
            for ((s, v), m) in var.iter_mut().zip(row).zip(&mean) {
                *s += (v - m) * (v - m);
            }
        }
        let sd = var
            .iter()
            .zip(&mean)
            .map(|(s, m)| {
                let sd = if rows.len() > 1 {
                    (s / (n - 1.0)).sqrt()
                } else {
                    0.0
                };
                // Relative threshold: a column that varies only by rounding is constant.
                if sd > 1e-12 * m.abs() && sd > 0.0 && sd.is_finite() {
                    sd
                } else {
                    1.0
                }
            })
            .collect();
        Ok(Self { mean, sd })
    }

    /// Number of columns this standardiser was fitted on.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Fitted column means.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Fitted column scales (standard deviations, 1 for constant columns).
    pub fn sd(&self) -> &[f64] {
        &self.sd
    }

    /// Standardises one value of column `col` (no bounds or finiteness check).
    #[inline]
    pub fn value(&self, col: usize, v: f64) -> f64 {
        (v - self.mean[col]) / self.sd[col]
    }

    /// Maps a raw value of column `col` back from z-score units.
    #[inline]
    pub fn inverse_value(&self, col: usize, z: f64) -> f64 {
        self.mean[col] + z * self.sd[col]
    }

    /// Standardises `x` into `out` (both of length [`Self::dim`]).
    pub fn transform_into(&self, x: &[f64], out: &mut [f64]) -> Result<(), LearnerError> {
        if x.len() != self.dim() || out.len() != self.dim() {
            return Err(LearnerError::Shape(format!(
                "row of length {} (output {}), standardiser has {} columns",
                x.len(),
                out.len(),
                self.dim()
            )));
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(LearnerError::NotFinite("row to standardise"));
        }
        for (k, (o, v)) in out.iter_mut().zip(x).enumerate() {
            *o = self.value(k, *v);
        }
        Ok(())
    }

    /// Standardises every row of a table.
    pub fn transform(&self, rows: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, LearnerError> {
        rows.iter()
            .map(|r| {
                let mut out = vec![0.0; self.dim()];
                self.transform_into(r, &mut out).map(|()| out)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn train_columns_get_zero_mean_unit_sd_and_constant_columns_stay_finite() {
        let rows = vec![
            vec![1.0, 5.0, 2.0],
            vec![3.0, 5.0, 4.0],
            vec![5.0, 5.0, 9.0],
        ];
        let s = Standardiser::fit(&rows).unwrap();
        let z = s.transform(&rows).unwrap();
        for k in [0, 2] {
            let m: f64 = z.iter().map(|r| r[k]).sum::<f64>() / 3.0;
            let v: f64 = z.iter().map(|r| (r[k] - m).powi(2)).sum::<f64>() / 2.0;
            assert!(m.abs() < 1e-12 && (v - 1.0).abs() < 1e-12);
        }
        assert_eq!(s.sd()[1], 1.0);
        assert!(z.iter().all(|r| r[1] == 0.0));
        // Test data is mapped with the training statistics, not its own.
        let t = s.transform(&[vec![3.0, 7.0, 5.0]]).unwrap();
        assert_eq!(t[0][0], 0.0);
        assert_eq!(t[0][1], 2.0);
        assert!((s.inverse_value(2, t[0][2]) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn rejects_ragged_empty_and_non_finite_input() {
        assert!(matches!(
            Standardiser::fit(&[]),
            Err(LearnerError::Empty(_))
        ));
        assert!(matches!(
            Standardiser::fit(&[vec![1.0], vec![1.0, 2.0]]),
            Err(LearnerError::Shape(_))
        ));
        assert!(matches!(
            Standardiser::fit(&[vec![f64::NAN]]),
            Err(LearnerError::NotFinite(_))
        ));
        let s = Standardiser::fit(&[vec![1.0, 2.0]]).unwrap();
        assert!(s.transform(&[vec![1.0]]).is_err());
    }
}
