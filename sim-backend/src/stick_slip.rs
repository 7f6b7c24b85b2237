//! One-degree-of-freedom stick–slip of a grasped object under a load that grows along a fixed
//! direction in (f_t, τ_n) space.
//!
//! The contact's true limit is the elliptic limit surface `(f_t/f_s)² + (τ_n/τ_s)² = 1`
//! (Howe & Cutkosky), of which the linear boundary of paper B (Eq. 4, 10) is a conservative
//! inner approximation. The load comes through a compliant drive (the other arm, the pushing
//! finger): it rises while the object sticks, drops to the kinetic level when the static limit
//! is reached, and then the object slides (Fig. 3).

/// Load direction: `f_t = a·L`, `τ_n = b·L` for a scalar load L.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadDirection {
    /// Tangential force per unit load.
    pub a: f64,
    /// Normal torque per unit load.
    pub b: f64,
}

/// State of the contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickSlip {
    /// Static limit of L along this direction.
    pub static_limit: f64,
    /// Kinetic level of L while sliding.
    pub kinetic_level: f64,
    /// Drive stiffness (load per unit drive travel).
    pub stiffness: f64,
    /// Relaxation time of a slip, s.
    pub relaxation_s: f64,
    /// Drive position.
    pub drive: f64,
    /// Object displacement relative to the hand.
    pub slip: f64,
    /// Whether the object is sliding.
    pub sliding: bool,
    /// Time of the first slip, s, if any.
    pub first_slip_s: Option<f64>,
}

/// Static limit of L along `dir` for the elliptic limit surface with axes `f_s`, `τ_s`.
pub fn static_limit(dir: LoadDirection, f_s: f64, tau_s: f64) -> f64 {
    1.0 / ((dir.a / f_s).powi(2) + (dir.b / tau_s).powi(2)).sqrt()
}

impl StickSlip {
    /// A contact at rest with the given limits.
    pub fn new(static_limit: f64, kinetic_ratio: f64, stiffness: f64) -> Self {
        Self {
            static_limit,
            kinetic_level: kinetic_ratio * static_limit,
            stiffness,
            relaxation_s: 0.004,
            drive: 0.0,
            slip: 0.0,
            sliding: false,
            first_slip_s: None,
        }
    }

    /// Current load L transmitted through the drive.
    pub fn load(&self) -> f64 {
        (self.stiffness * (self.drive - self.slip)).max(0.0)
    }

    /// Advances by `dt` with the drive moving at `velocity`; `t` is the time after the step.
    pub fn step(&mut self, dt: f64, velocity: f64, t: f64) {
        self.drive += velocity * dt;
        let load = self.load();
        if !self.sliding && load >= self.static_limit {
            self.sliding = true;
            self.first_slip_s.get_or_insert(t);
        }
        if self.sliding {
            // Viscous relaxation of the excess load over kinetic friction; exact for the
            // linear ODE over one step, so any dt is stable.
            let excess = load - self.kinetic_level;
            if excess > 0.0 {
                let decay = 1.0 - (-dt / self.relaxation_s).exp();
                self.slip += decay * excess / self.stiffness;
            } else {
                // The drive stopped pushing: the object sticks again.
                self.sliding = false;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rises_peaks_at_the_static_limit_and_drops_to_kinetic() {
        let mut c = StickSlip::new(6.0, 0.7, 600.0);
        let (dt, v) = (1.0 / 6500.0, 0.01);
        let mut max: f64 = 0.0;
        let mut t = 0.0;
        for _ in 0..13_000 {
            t += dt;
            c.step(dt, v, t);
            max = max.max(c.load());
        }
        assert!((max - 6.0).abs() < 0.02, "peak {max}");
        assert!(
            c.sliding && (c.load() - 4.2).abs() < 0.2,
            "plateau {}",
            c.load()
        );
        let first = c.first_slip_s.unwrap();
        assert!((first - 1.0).abs() < 0.01, "first slip {first}");
    }

    #[test]
    fn ellipse_limit_along_axes_and_diagonal() {
        assert!((static_limit(LoadDirection { a: 1.0, b: 0.0 }, 5.0, 0.2) - 5.0).abs() < 1e-12);
        assert!((static_limit(LoadDirection { a: 0.0, b: 1.0 }, 5.0, 0.2) - 0.2).abs() < 1e-12);
        let l = static_limit(LoadDirection { a: 1.0, b: 0.04 }, 5.0, 0.2);
        assert!(((l / 5.0).powi(2) + (0.04 * l / 0.2).powi(2) - 1.0).abs() < 1e-12);
    }
}
