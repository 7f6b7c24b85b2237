//! A small box-constrained quasi-Newton minimiser for the handful of GP hyperparameters.
//!
//! Written here rather than pulled in (argmin) because the problem is tiny (2–10 variables),
//! the dependency is large, and we need nothing beyond BFGS with a backtracking line search.

/// Outcome of one minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct MinimizerReport {
    /// Best point found.
    pub x: Vec<f64>,
    /// Objective at `x`.
    pub value: f64,
    /// Iterations used.
    pub iterations: usize,
    /// Whether the gradient-norm tolerance was met.
    pub converged: bool,
}

/// BFGS on a box: steps are projected onto `[lower, upper]`; the inverse Hessian is reset
/// when the curvature condition fails.
#[derive(Debug, Clone)]
pub struct Minimizer {
    /// Lower bounds.
    pub lower: Vec<f64>,
    /// Upper bounds.
    pub upper: Vec<f64>,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Stop when the projected gradient's max-norm is below this.
    pub gradient_tolerance: f64,
}

impl Minimizer {
    fn project(&self, x: &mut [f64]) {
        for ((v, lo), hi) in x.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// Projected gradient: components pushing out of the box at an active bound are zeroed.
    fn projected(&self, x: &[f64], g: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(g)
            .enumerate()
            .map(|(i, (xi, gi))| {
                let at_lo = *xi <= self.lower[i] && *gi > 0.0;
                let at_hi = *xi >= self.upper[i] && *gi < 0.0;
                if at_lo || at_hi { 0.0 } else { *gi }
            })
            .collect()
    }

    /// Minimises `f`, which returns the value and gradient, or `None` where it is undefined
    /// (treated as +∞ by the line search).
    pub fn minimize<F>(&self, x0: &[f64], mut f: F) -> Option<MinimizerReport>
    where
        F: FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
    {
        let n = x0.len();
        let mut x = x0.to_vec();
        self.project(&mut x);
        let (mut fx, mut g) = f(&x)?;
        if !fx.is_finite() {
            return None;
        }
        let mut h = identity(n);
        let mut converged = false;
        let mut iterations = 0;
        for it in 0..self.max_iterations {
            iterations = it + 1;
            let pg = self.projected(&x, &g);
            if pg.iter().fold(0.0f64, |m, v| m.max(v.abs())) < self.gradient_tolerance {
                converged = true;
                break;
            }
            let mut dir: Vec<f64> = (0..n)
                .map(|i| -(0..n).map(|j| h[i][j] * pg[j]).sum::<f64>())
                .collect();
            let mut slope: f64 = dir.iter().zip(&pg).map(|(d, gi)| d * gi).sum();
            if slope >= 0.0 {
                h = identity(n);
                dir = pg.iter().map(|v| -v).collect();
                slope = -pg.iter().map(|v| v * v).sum::<f64>();
            }
            // Backtracking Armijo line search on the projected path.
            let mut step = 1.0;
            let mut accepted = None;
            for _ in 0..40 {
                let mut xn: Vec<f64> = x.iter().zip(&dir).map(|(a, d)| a + step * d).collect();
                self.project(&mut xn);
                if let Some((fv, gv)) = f(&xn)
                    && fv.is_finite()
                    && fv <= fx + 1e-4 * step * slope.min(0.0)
                {
                    accepted = Some((xn, fv, gv));
                    break;
                }
                step *= 0.5;
            }
            let Some((xn, fnew, gnew)) = accepted else {
                break;
            };
            let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
            let yv: Vec<f64> = gnew.iter().zip(&g).map(|(a, b)| a - b).collect();
            let sy: f64 = s.iter().zip(&yv).map(|(a, b)| a * b).sum();
            let small_step = s.iter().fold(0.0f64, |m, v| m.max(v.abs())) < 1e-12;
            x = xn;
            g = gnew;
            let improvement = fx - fnew;
            fx = fnew;
            if small_step || improvement.abs() < 1e-12 * (1.0 + fx.abs()) {
                converged = true;
                break;
            }
            if sy > 1e-12 {
                bfgs_update(&mut h, &s, &yv, sy);
            } else {
                h = identity(n);
            }
        }
        Some(MinimizerReport {
            x,
            value: fx,
            iterations,
            converged,
        })
    }
}

fn identity(n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect()
}

/// Inverse-Hessian BFGS update (Nocedal & Wright, Eq. 6.17).
fn bfgs_update(h: &mut [Vec<f64>], s: &[f64], y: &[f64], sy: f64) {
    let n = s.len();
    let rho = 1.0 / sy;
    let hy: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| h[i][j] * y[j]).sum())
        .collect();
    let yhy: f64 = y.iter().zip(&hy).map(|(a, b)| a * b).sum();
    for i in 0..n {
        for j in 0..n {
            h[i][j] += -rho * (hy[i] * s[j] + s[i] * hy[j]) + (rho * rho * yhy + rho) * s[i] * s[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimizes_rosenbrock() {
        let m = Minimizer {
            lower: vec![-5.0; 2],
            upper: vec![5.0; 2],
            max_iterations: 500,
            gradient_tolerance: 1e-8,
        };
        let r = m
            .minimize(&[-1.2, 1.0], |x| {
                let (a, b) = (x[0], x[1]);
                let f = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
                let g = vec![
                    -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                    200.0 * (b - a * a),
                ];
                Some((f, g))
            })
            .unwrap();
        assert!(
            (r.x[0] - 1.0).abs() < 1e-4 && (r.x[1] - 1.0).abs() < 1e-4,
            "{:?}",
            r
        );
    }

    #[test]
    fn respects_bounds() {
        let m = Minimizer {
            lower: vec![1.0],
            upper: vec![3.0],
            max_iterations: 100,
            gradient_tolerance: 1e-10,
        };
        let r = m
            .minimize(&[2.0], |x| Some((x[0] * x[0], vec![2.0 * x[0]])))
            .unwrap();
        assert_eq!(r.x, vec![1.0]);
    }
}
