//! Scripted live scenarios for the `glance-sim` process.

use glance::slip::TrainingAction;
use rand::{SeedableRng, rngs::SmallRng};
use rand_distr::{Distribution, StandardNormal};

use crate::actions::{
    ActionSetup, GRIP_FORCE_VARIATION, LoadProfile, SENSOR_RATE_HZ, hand_wrench, load_profile,
};
use crate::campaign::Campaign;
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
    /// Paper B's training actions of one kind, each its own grasp, then nothing held.
    Training(TrainingPlay),
}

/// Released time before, between and after the actions of [`Scenario::Training`], s: each
/// action is then one grasp episode of its own in a recording.
const TRAINING_GAP_S: f64 = 0.3;

/// The training actions of one kind, played in real time: what a robot does to collect
/// training data for the slip model (paper B, Section V-A), as the live streams show it.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingPlay {
    /// Each action with the grip force the hand actually applies and its contact load.
    actions: Vec<(ActionSetup, LoadProfile)>,
    /// Start of each action, scenario time, s.
    starts: Vec<f64>,
    /// When the last action has ended and the hand has let go, s.
    end_s: f64,
}

impl TrainingPlay {
    /// `count` actions of `action` with grip force `f_n` on the default box, at the grasp
    /// positions, ramps and lever arms of a [`Campaign`] with `seed`. The applied grip force
    /// varies from action to action as in the offline campaign.
    pub fn new(action: TrainingAction, count: usize, f_n: f64, seed: u64) -> Self {
        let campaign = Campaign {
            slides: count,
            pushes: count,
            rotations: count,
            tests: 0,
            f_n,
            seed,
            ..Campaign::default()
        };
        let plan = campaign.plan();
        let mut rng = SmallRng::seed_from_u64(seed ^ 0x7a1e);
        let mut t = TRAINING_GAP_S;
        let mut starts = Vec::with_capacity(count);
        let actions = plan
            .training(action)
            .iter()
            .map(|setup| {
                let z: f64 = StandardNormal.sample(&mut rng);
                let applied = setup.f_n * (1.0 + GRIP_FORCE_VARIATION * z).max(0.5);
                let load = load_profile(setup, applied, &campaign.object);
                starts.push(t);
                t += load.loads.len() as f64 / SENSOR_RATE_HZ + TRAINING_GAP_S;
                (*setup, load)
            })
            .collect();
        Self {
            actions,
            starts,
            end_s: t,
        }
    }

    /// The actions' set-ups, in the order they are played.
    pub fn setups(&self) -> impl Iterator<Item = &ActionSetup> {
        self.actions.iter().map(|(s, _)| s)
    }

    /// When the scenario is over, s.
    pub fn end_s(&self) -> f64 {
        self.end_s
    }

    fn frame(&self, t: f64) -> Frame {
        let k = self.starts.partition_point(|&s| s <= t);
        let released = Frame {
            force: [0.0; 3],
            torque: [0.0; 3],
            grasp: None,
            phase: "release",
            slipped: false,
        };
        let Some(k) = k.checked_sub(1) else {
            return released;
        };
        let (setup, load) = &self.actions[k];
        let i = ((t - self.starts[k]) * SENSOR_RATE_HZ) as usize;
        let Some(&l) = load.loads.get(i) else {
            return released;
        };
        let (force, torque) = hand_wrench(setup, l);
        Frame {
            force,
            torque,
            grasp: Some((setup.x, setup.f_n)),
            phase: setup.action.as_str(),
            slipped: load.slip_sample.is_some_and(|s| i >= s),
        }
    }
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
    /// Which repetition of the scenario the last frame belonged to.
    run: Option<u64>,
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
            run: None,
        }
    }

    fn frame(&mut self, t: f64) -> Frame {
        // Each repetition starts unslipped. Keyed on the repetition, not on a frame early in
        // it: a simulator stalled across the wrap-around (a loaded machine) skips those
        // frames, and the last run's slip would carry over into the next pour.
        let run = (t / MANIPULATE_DURATION_S).floor().max(0.0) as u64;
        if self.run != Some(run) {
            self.run = Some(run);
            self.slipped_at = None;
        }
        let t = t % MANIPULATE_DURATION_S;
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
            Self::Training(p) => p.frame(t),
        }
    }

    /// When a scenario that ends is over, s; `None` for those that go on until stopped.
    pub fn end_s(&self) -> Option<f64> {
        match self {
            Self::Training(p) => Some(p.end_s()),
            Self::Manipulate(_) | Self::Hold { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stick_slip::static_limit;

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

    #[test]
    fn every_repetition_slips_at_the_same_time_even_if_its_start_is_skipped() {
        let mut s = Scenario::Manipulate(Manipulate::new());
        let first_slip = |s: &mut Scenario, from: f64| {
            let mut t = from;
            while t < from + MANIPULATE_DURATION_S {
                if s.frame(t).slipped {
                    return Some(t - from);
                }
                t += 1.0 / 650.0;
            }
            None
        };
        let a = first_slip(&mut s, 0.0).expect("first run slips");
        // Finish the first run (slipped through the release), then stall across the
        // wrap-around: the second run's first 0.3 s are never simulated.
        let mut t = a;
        while t < MANIPULATE_DURATION_S - 0.01 {
            assert!(s.frame(t).slipped, "unslipped at {t} s");
            t += 1.0 / 650.0;
        }
        let skipped = MANIPULATE_DURATION_S + 0.3;
        assert!(!s.frame(skipped).slipped, "the old slip carried over");
        let b = first_slip(&mut s, skipped).expect("second run slips") + 0.3;
        assert!((a - b).abs() < 2.0 / 650.0, "first run {a} s, second {b} s");
    }

    #[test]
    fn training_plays_each_action_as_its_own_grasp_up_to_the_true_limit_then_ends() {
        let play = TrainingPlay::new(TrainingAction::Push, 3, 12.0, 5);
        let object = FrictionBox::default();
        let setups: Vec<ActionSetup> = play.setups().copied().collect();
        assert_eq!(setups.len(), 3);
        let mut s = Scenario::Training(play);
        let end = s.end_s().expect("the training scenario ends");
        // Per grasp: its position, the largest torque about x_H, whether it slipped.
        let mut grasps: Vec<(f64, f64, bool)> = Vec::new();
        let mut held = None;
        let mut t = 0.0;
        while t < end + 0.5 {
            let f = s.frame(t);
            if f.grasp != held {
                if let Some((x, _)) = f.grasp {
                    grasps.push((x, 0.0, false));
                }
                held = f.grasp;
            }
            match grasps.last_mut() {
                Some(g) if f.grasp.is_some() => {
                    g.1 = g.1.max(f.torque[0]);
                    g.2 |= f.slipped;
                }
                _ => assert!(
                    f.force == [0.0; 3] && f.torque == [0.0; 3],
                    "released at {t}"
                ),
            }
            t += 1.0 / SENSOR_RATE_HZ;
        }
        assert_eq!(grasps.len(), 3);
        for ((x, peak, slipped), setup) in grasps.iter().zip(&setups) {
            assert_eq!(*x, setup.x);
            assert!(slipped, "every action ends in slip");
            // The applied grip force varies by a few percent around the commanded one.
            let (f_s, tau_s) = (
                object.f_slip(setup.x, setup.f_n),
                object.tau_slip(setup.x, setup.f_n),
            );
            let truth = setup.direction.b * static_limit(setup.direction, f_s, tau_s);
            assert!(
                (peak / truth - 1.0).abs() < 0.15,
                "peak {peak} truth {truth}"
            );
        }
        assert!(s.frame(end).grasp.is_none());
    }
}
