//! A small dense two-phase simplex for the grasp-wrench LPs of [`super::stability`]:
//! minimise `c·x` subject to `A x = b`, `x ≥ 0`.
//!
//! The problems are tiny (≤ 9 rows, ≤ 70 columns) and solved ~15 times per grasp, so a dense
//! tableau is the fastest choice; Bland's rule (lowest index enters and leaves) rules out
//! cycling on the degenerate capacity rows (their right-hand side is 0).

/// Pivot and feasibility tolerance (the rows are scaled to O(1–100) N).
const EPS: f64 = 1e-9;
/// Iteration cap: far above what Bland's rule needs here; hitting it reports `Failed`.
const MAX_PIVOTS: usize = 5000;

/// Outcome of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LpResult {
    /// Optimal value and a solution.
    Optimal(f64, Vec<f64>),
    /// No `x ≥ 0` satisfies `A x = b`.
    Infeasible,
    /// The objective is unbounded below.
    Unbounded,
    /// The iteration cap was hit (numerical trouble).
    Failed,
}

/// Dense tableau: `m` constraint rows then the objective row, `cols + 1` entries each
/// (the last is the right-hand side).
struct Tableau {
    t: Vec<f64>,
    width: usize,
    m: usize,
    basis: Vec<usize>,
}

impl Tableau {
    fn at(&self, r: usize, c: usize) -> f64 {
        self.t[r * self.width + c]
    }

    fn pivot(&mut self, r: usize, c: usize) {
        let w = self.width;
        let p = self.at(r, c);
        for j in 0..w {
            self.t[r * w + j] /= p;
        }
        for i in 0..=self.m {
            if i == r {
                continue;
            }
            let f = self.t[i * w + c];
            if f != 0.0 {
                for j in 0..w {
                    self.t[i * w + j] -= f * self.t[r * w + j];
                }
            }
        }
        self.basis[r] = c;
    }

    /// Run simplex iterations with entering columns limited to `< allowed`. `Ok(true)` when
    /// optimal, `Ok(false)` when unbounded, `Err(())` at the cap.
    fn iterate(&mut self, allowed: usize) -> Result<bool, ()> {
        let rhs = self.width - 1;
        for _ in 0..MAX_PIVOTS {
            let obj = self.m;
            let Some(c) = (0..allowed).find(|&j| self.at(obj, j) < -EPS) else {
                return Ok(true);
            };
            let mut best: Option<(f64, usize)> = None;
            for r in 0..self.m {
                let a = self.at(r, c);
                if a > EPS {
                    let ratio = self.at(r, rhs) / a;
                    let better = match best {
                        None => true,
                        Some((q, br)) => {
                            ratio < q - EPS || (ratio <= q + EPS && self.basis[r] < self.basis[br])
                        }
                    };
                    if better {
                        best = Some((ratio, r));
                    }
                }
            }
            let Some((_, r)) = best else {
                return Ok(false);
            };
            self.pivot(r, c);
        }
        Err(())
    }
}

/// Minimise `c·x` s.t. `a x = b` (`a` row-major, `b.len()` rows × `c.len()` columns), `x ≥ 0`.
pub(crate) fn solve(a: &[f64], b: &[f64], c: &[f64]) -> LpResult {
    let (m, n) = (b.len(), c.len());
    debug_assert_eq!(a.len(), m * n);
    // Columns: n originals, m artificials, rhs.
    let width = n + m + 1;
    let mut t = vec![0.0; (m + 1) * width];
    for r in 0..m {
        let s = if b[r] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..n {
            t[r * width + j] = s * a[r * n + j];
        }
        t[r * width + n + r] = 1.0;
        t[r * width + width - 1] = s * b[r];
    }
    // Phase 1 objective: sum of artificials, expressed in the non-basic columns.
    for r in 0..m {
        for j in 0..width {
            if !(n..n + m).contains(&j) {
                t[m * width + j] -= t[r * width + j];
            }
        }
    }
    let mut tab = Tableau {
        t,
        width,
        m,
        basis: (n..n + m).collect(),
    };
    if tab.iterate(n + m).is_err() {
        return LpResult::Failed;
    }
    let scale = 1.0 + b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    if -tab.at(m, width - 1) > 1e-7 * scale {
        return LpResult::Infeasible;
    }
    // Drive artificials out of the basis where a real column can replace them.
    for r in 0..m {
        if tab.basis[r] >= n
            && let Some(j) = (0..n).find(|&j| tab.at(r, j).abs() > 1e-7)
        {
            tab.pivot(r, j);
        }
    }
    // Phase 2 objective row: c minus its basic part.
    let obj = &mut tab.t[m * width..(m + 1) * width];
    obj.fill(0.0);
    obj[..n].copy_from_slice(c);
    for r in 0..m {
        let k = tab.basis[r];
        if k < n && c[k] != 0.0 {
            let f = c[k];
            for j in 0..width {
                tab.t[m * width + j] -= f * tab.t[r * width + j];
            }
        }
    }
    match tab.iterate(n) {
        Err(()) => LpResult::Failed,
        Ok(false) => LpResult::Unbounded,
        Ok(true) => {
            let mut x = vec![0.0; n];
            for r in 0..m {
                if tab.basis[r] < n {
                    x[tab.basis[r]] = tab.at(r, width - 1);
                }
            }
            let value = c.iter().zip(&x).map(|(c, x)| c * x).sum();
            LpResult::Optimal(value, x)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_lps() {
        // min −x − y s.t. x + s1 = 2, y + s2 = 3 → −5.
        let a = [1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0];
        match solve(&a, &[2.0, 3.0], &[-1.0, -1.0, 0.0, 0.0]) {
            LpResult::Optimal(v, x) => {
                assert!((v + 5.0).abs() < 1e-9 && (x[0] - 2.0).abs() < 1e-9);
            }
            r => panic!("{r:?}"),
        }
        // x − y = −1 with x, y ≥ 0, min x → 0 (y = 1).
        match solve(&[1.0, -1.0], &[-1.0], &[1.0, 0.0]) {
            LpResult::Optimal(v, x) => assert!(v.abs() < 1e-9 && (x[1] - 1.0).abs() < 1e-9),
            r => panic!("{r:?}"),
        }
        // x + y = −1 infeasible.
        assert_eq!(
            solve(&[1.0, 1.0], &[-1.0], &[1.0, 1.0]),
            LpResult::Infeasible
        );
        // min −x s.t. x − y = 0 unbounded.
        assert_eq!(
            solve(&[1.0, -1.0], &[0.0], &[-1.0, 0.0]),
            LpResult::Unbounded
        );
    }
}
