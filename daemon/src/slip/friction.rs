//! Friction model of paper B, Section III-A.

/// Maximum static friction force, `f_slip = μ_s f_n` (paper B, Eq. 2).
pub fn f_slip(mu_s: f64, f_n: f64) -> f64 {
    mu_s * f_n
}

/// Maximum static friction torque, `τ_slip = β_s f_n^{4/3}` (paper B, Eq. 3).
pub fn tau_slip(beta_s: f64, f_n: f64) -> f64 {
    beta_s * f_n.powf(4.0 / 3.0)
}

/// Whether `f_t` stays below the Coulomb limit `μ_s f_n` (paper B, Eq. 1).
pub fn sticks(f_t: f64, mu_s: f64, f_n: f64) -> bool {
    f_t < f_slip(mu_s, f_n)
}

/// The linear boundary joining `(f_slip, 0)` and `(0, τ_slip)`:
/// `h_lin(τ_n) = −(f_slip/τ_slip) τ_n + f_slip` (paper B, Eq. 10). Equivalent to Eq. 4,
/// `f_t/μ_s + τ_n/β = f_n`, with `β = τ_slip / f_n`.
pub fn h_lin(tau_n: f64, f_slip: f64, tau_slip: f64) -> f64 {
    -(f_slip / tau_slip) * tau_n + f_slip
}

/// Normalised load on the linear boundary, `f_t/f_slip + τ_n/τ_slip`: below 1 the grasp holds
/// (Eq. 10 rearranged), 1 on the boundary.
pub fn linear_load(f_t: f64, tau_n: f64, f_slip: f64, tau_slip: f64) -> f64 {
    f_t / f_slip + tau_n / tau_slip
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq4_and_eq10_agree() {
        let (mu, beta, fn_) = (0.6, 0.004, 12.0);
        let fs = f_slip(mu, fn_);
        let ts = tau_slip(beta, fn_);
        for tau in [0.0, 0.2 * ts, 0.7 * ts, ts] {
            let ft = h_lin(tau, fs, ts);
            // Eq. 4 with β = τ_slip / f_n.
            let lhs = ft / mu + tau / (ts / fn_);
            assert!((lhs - fn_).abs() < 1e-12);
            assert!((linear_load(ft, tau, fs, ts) - 1.0).abs() < 1e-12);
        }
        assert!((tau_slip(1.0, 8.0) - 16.0).abs() < 1e-12);
        assert!(sticks(7.1, 0.6, 12.0) && !sticks(7.3, 0.6, 12.0));
    }
}
