//! Scripted live scenarios for the `glance-sim` process.

use crate::object::FrictionBox;

/// Standard gravity, m/s².
const G: f64 = 9.81;

/// One instant of a scenario, in the hand frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// True hand-frame force, N.
    pub force: [f64; 3],
    /// True hand-frame torque, N·m.
    pub torque: [f64; 3],
    /// The grasp: (position along the box, grip force), or `None` when nothing is held.
    pub grasp: Option<(f64, f64)>,
    /// Phase name, for logs.
    pub phase: &'static str,
    /// Whether the object has slipped in the hand (ground truth, for evaluation only).
    pub slipped: bool,
}

/// A scripted scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Scenario {
    /// Grasp, lift and transport the box, then pour: the box rests on the bowl's edge and the
    /// torque about x_H grows until it crosses the slip boundary and the box rotates in the
    /// hand (paper B, Fig. 6); finally release.
    Manipulate(Manipulate),
    /// Hold a constant hand-frame wrench at a fixed grasp, for tests and benchmarks.
    Hold {
        /// Grasp position, m.
        x: f64,
        /// Grip force, N.
        f_n: f64,
        /// Hand-frame force.
        force: [f64; 3],
        /// Hand-frame torque.
        torque: [f64; 3],
    },
}

/// State of the manipulation scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Manipulate {
    /// The object.
    pub object: FrictionBox,
    /// Grasp position, m.
    pub x: f64,
    /// Grip force, N.
    pub f_n: f64,
    /// Time of the slip, s, once it happened.
    pub slipped_at: Option<f64>,
    /// Torque at the moment of slip, N·m.
    torque_at_slip: f64,
}

/// Phase boundaries of [`Scenario::Manipulate`], s.
pub const MANIPULATE_PHASES: [(&str, f64); 5] = [
    ("approach", 0.0),
    ("lift", 0.4),
    ("transport", 1.4),
    ("pour", 2.6),
    ("release", 5.6),
];
/// Duration of one run of [`Scenario::Manipulate`], s.
pub const MANIPULATE_DURATION_S: f64 = 6.2;

impl Manipulate {
    /// The default run: the box held at 12 cm with 12 N.
    pub fn new() -> Self {
        Self {
            object: FrictionBox::default(),
            x: 0.12,
            f_n: 12.0,
            slipped_at: None,
            torque_at_slip: 0.0,
        }
    }

    fn frame(&mut self, t: f64) -> Frame {
        let t = t % MANIPULATE_DURATION_S;
        if t < 0.05 {
            self.slipped_at = None;
        }
        let phase = MANIPULATE_PHASES
            .iter()
            .rev()
            .find(|(_, s)| t >= *s)
            .map(|(n, _)| *n)
            .unwrap_or("approach");
        let m = self.object.mass;
        let grasp = Some((self.x, self.f_n));
        let (f_s, tau_s) = (
            self.object.f_slip(self.x, self.f_n),
            self.object.tau_slip(self.x, self.f_n),
        );
        let weight = m * G;
        // Centre of mass 5 mm off the grasp axis: the weight adds a small torque about x_H.
        let tau_weight = weight * 0.005;
        match phase {
            "approach" => Frame {
                force: [0.0; 3],
                torque: [0.0; 3],
                grasp: None,
                phase,
                slipped: false,
            },
            "lift" => {
                // Weight taken up smoothly with an upward acceleration bump.
                let u = ((t - 0.4) / 1.0).clamp(0.0, 1.0);
                let s = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
                let acc = 2.5 * (std::f64::consts::PI * u).sin();
                let fz = s * weight + m * acc;
                Frame {
                    force: [0.0, 0.0, fz],
                    torque: [s * tau_weight, 0.0, 0.0],
                    grasp,
                    phase,
                    slipped: false,
                }
            }
            "transport" => {
                let u = (t - 1.4) / 1.2;
                let ay = 4.0 * (std::f64::consts::TAU * u).sin();
                Frame {
                    force: [0.0, m * ay, weight],
                    torque: [tau_weight, 0.0, 0.0],
                    grasp,
                    phase,
                    slipped: false,
                }
            }
            "pour" => {
                // The box rests on the bowl's edge; the arm moves up, so the edge's reaction
                // torque about x_H grows linearly to 1.3 τ_slip over 3 s.
                let u = (t - 2.6) / 3.0;
                let tau = tau_weight + u * (1.3 * tau_s - tau_weight);
                let f = [0.0, 0.0, weight];
                let load = (weight / f_s).powi(2) + (tau / tau_s).powi(2);
                if self.slipped_at.is_none() && load >= 1.0 {
                    self.slipped_at = Some(t);
                    self.torque_at_slip = tau;
                }
                let torque = match self.slipped_at {
                    // Rotating in the hand: kinetic torsional friction.
                    Some(_) => self.object.kinetic_ratio * self.torque_at_slip,
                    None => tau,
                };
                Frame {
                    force: f,
                    torque: [torque, 0.0, 0.0],
                    grasp,
                    phase,
                    slipped: self.slipped_at.is_some(),
                }
            }
            _ => Frame {
                force: [0.0; 3],
                torque: [0.0; 3],
                grasp: None,
                phase,
                slipped: self.slipped_at.is_some(),
            },
        }
    }
}

impl Default for Manipulate {
    fn default() -> Self {
        Self::new()
    }
}

impl Scenario {
    /// The frame at scenario time `t`, s.
    pub fn frame(&mut self, t: f64) -> Frame {
        match self {
            Self::Manipulate(m) => m.frame(t),
            Self::Hold {
                x,
                f_n,
                force,
                torque,
            } => Frame {
                force: *force,
                torque: *torque,
                grasp: Some((*x, *f_n)),
                phase: "hold",
                slipped: false,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manipulation_slips_during_the_pour_and_only_then() {
        let mut s = Scenario::Manipulate(Manipulate::new());
        let mut first = None;
        let mut t = 0.0;
        while t < MANIPULATE_DURATION_S {
            let f = s.frame(t);
            if f.slipped && first.is_none() {
                first = Some((t, f.phase));
            }
            t += 1.0 / 650.0;
        }
        let (t, phase) = first.expect("the pour crosses the boundary");
        assert_eq!(phase, "pour");
        assert!(t > 3.5 && t < 5.6, "slip at {t}");
    }
}
