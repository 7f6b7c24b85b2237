//! The grasped object: a box of length `length` along x_O, held by the hand at x ∈ (0, length).

use glance::slip::friction;

/// A box whose contact friction varies smoothly along its length (e.g. a printed cardboard
/// box with a varnished and a matt region).
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionBox {
    /// Length along x_O, m.
    pub length: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Mean static friction coefficient.
    pub mu_mean: f64,
    /// Amplitude of its variation along x.
    pub mu_amplitude: f64,
    /// Mean torsional coefficient β_s (paper B, Eq. 3), N·m / N^{4/3}.
    pub beta_mean: f64,
    /// Amplitude of its variation along x.
    pub beta_amplitude: f64,
    /// Kinetic / static friction ratio (μ_k/μ_s < 1 gives stick–slip).
    pub kinetic_ratio: f64,
}

impl Default for FrictionBox {
    fn default() -> Self {
        Self {
            length: 0.30,
            mass: 0.35,
            mu_mean: 0.55,
            mu_amplitude: 0.15,
            beta_mean: 0.0036,
            beta_amplitude: 0.0012,
            kinetic_ratio: 0.72,
        }
    }
}

impl FrictionBox {
    /// Static friction coefficient at grasp position `x`.
    pub fn mu_s(&self, x: f64) -> f64 {
        let u = x / self.length;
        self.mu_mean + self.mu_amplitude * (std::f64::consts::TAU * 0.8 * u + 0.4).sin()
    }

    /// Torsional coefficient β_s at grasp position `x`.
    pub fn beta_s(&self, x: f64) -> f64 {
        let u = x / self.length;
        self.beta_mean + self.beta_amplitude * (std::f64::consts::TAU * 0.6 * u - 0.9).cos()
    }

    /// True f_slip at `x` under normal force `f_n` (paper B, Eq. 2).
    pub fn f_slip(&self, x: f64, f_n: f64) -> f64 {
        friction::f_slip(self.mu_s(x), f_n)
    }

    /// True τ_slip at `x` under normal force `f_n` (paper B, Eq. 3).
    pub fn tau_slip(&self, x: f64, f_n: f64) -> f64 {
        friction::tau_slip(self.beta_s(x), f_n)
    }
}
