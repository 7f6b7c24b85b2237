//! The data-collection campaign of paper B, Section V: 14 sliding examples for f_slip, 10
//! pushing examples for τ_slip, 10 rotations for the separate τ_slip GP, and held-out test
//! actions "in different configurations compared to the ones used for training".

use glance::slip::{SensorMount, TrainingAction};
use rand::{Rng, SeedableRng, rngs::SmallRng};

use crate::actions::{ActionRun, ActionSetup, simulate};
use crate::ft_sensor::{FtSensor, FtSensorModel};
use crate::object::FrictionBox;

/// Sizes and ranges of the campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    /// The object.
    pub object: FrictionBox,
    /// Grip force of every action, N.
    pub f_n: f64,
    /// Sliding examples (paper: 14).
    pub slides: usize,
    /// Pushing examples (paper: 10).
    pub pushes: usize,
    /// Rotation examples (paper: 10).
    pub rotations: usize,
    /// Held-out test pushes for τ_slip and test slides for f_slip, each.
    pub tests: usize,
    /// Sensor model.
    pub sensor: FtSensorModel,
    /// Seed of everything random.
    pub seed: u64,
}

impl Default for Campaign {
    fn default() -> Self {
        Self {
            object: FrictionBox::default(),
            f_n: 12.0,
            slides: 14,
            pushes: 10,
            rotations: 10,
            tests: 8,
            sensor: FtSensorModel::ATI_MINI45,
            seed: 1,
        }
    }
}

/// The simulated runs of a campaign.
#[derive(Debug, Clone)]
pub struct CampaignRuns {
    /// Sliding actions (f_slip training).
    pub slides: Vec<ActionRun>,
    /// Pushes on a corner (τ_slip training).
    pub pushes: Vec<ActionRun>,
    /// Rotations of the hand (separate τ_slip training).
    pub rotations: Vec<ActionRun>,
    /// Held-out "manual" tests of f_slip: slides at other positions and directions.
    pub test_slides: Vec<ActionRun>,
    /// Held-out "manual" pushes for τ_slip at other positions and lever arms.
    pub test_pushes: Vec<ActionRun>,
}

/// Evenly spaced grasp positions over the graspable part of the box, with a seeded jitter.
fn positions(n: usize, object: &FrictionBox, rng: &mut SmallRng, jitter: f64) -> Vec<f64> {
    let (lo, hi) = (0.02, object.length - 0.02);
    (0..n)
        .map(|i| {
            let u = if n > 1 {
                i as f64 / (n - 1) as f64
            } else {
                0.5
            };
            (lo + u * (hi - lo) + rng.random_range(-jitter..=jitter)).clamp(lo, hi)
        })
        .collect()
}

/// The set-ups of a campaign's actions, before simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignPlan {
    /// Sliding actions (f_slip training).
    pub slides: Vec<ActionSetup>,
    /// Pushes on a corner (τ_slip training).
    pub pushes: Vec<ActionSetup>,
    /// Rotations of the hand (separate τ_slip training).
    pub rotations: Vec<ActionSetup>,
    /// Held-out test slides.
    pub test_slides: Vec<ActionSetup>,
    /// Held-out test pushes.
    pub test_pushes: Vec<ActionSetup>,
}

impl CampaignPlan {
    /// The training set-ups of `action`.
    pub fn training(&self, action: TrainingAction) -> &[ActionSetup] {
        match action {
            TrainingAction::Slide => &self.slides,
            TrainingAction::Push => &self.pushes,
            TrainingAction::Rotate => &self.rotations,
        }
    }
}

impl Campaign {
    /// Every action's set-up: grasp positions evenly spread with a seeded jitter, ramp
    /// durations, lever arms and offsets drawn from the campaign's seed.
    pub fn plan(&self) -> CampaignPlan {
        let mut rng = SmallRng::seed_from_u64(self.seed);
        let o = &self.object;
        let ramp = |rng: &mut SmallRng| rng.random_range(0.6..1.0);
        let slides = positions(self.slides, o, &mut rng, 0.003)
            .into_iter()
            .map(|x| ActionSetup::slide(x, self.f_n, ramp(&mut rng)))
            .collect();
        let pushes = positions(self.pushes, o, &mut rng, 0.003)
            .into_iter()
            .map(|x| {
                let (r, lever) = (ramp(&mut rng), rng.random_range(0.09..0.11));
                ActionSetup::push(x, self.f_n, lever, r)
            })
            .collect();
        let rotations = positions(self.rotations, o, &mut rng, 0.003)
            .into_iter()
            .map(|x| {
                let (r, offset) = (ramp(&mut rng), rng.random_range(0.018..0.024));
                ActionSetup::rotate(x, self.f_n, offset, r)
            })
            .collect();
        // Tests sit between the training positions, with other directions and lever arms.
        let test_slides = (0..self.tests)
            .map(|_| {
                let x = rng.random_range(0.03..o.length - 0.03);
                let mut s = ActionSetup::slide(x, self.f_n, ramp(&mut rng));
                s.in_plane_angle = rng.random_range(-0.6..0.6);
                s.direction.b = rng.random_range(0.0..0.004);
                s
            })
            .collect();
        let test_pushes = (0..self.tests)
            .map(|_| {
                let x = rng.random_range(0.03..o.length - 0.03);
                let (r, lever) = (ramp(&mut rng), rng.random_range(0.08..0.14));
                ActionSetup::push(x, self.f_n, lever, r)
            })
            .collect();
        CampaignPlan {
            slides,
            pushes,
            rotations,
            test_slides,
            test_pushes,
        }
    }

    /// Simulates every action of [`Campaign::plan`] with the simulated hand's mount.
    pub fn run(&self) -> CampaignRuns {
        let plan = self.plan();
        let mut sensor = FtSensor::new(self.sensor, self.seed.wrapping_mul(7919));
        let mount = SensorMount::SIMULATED_HAND;
        let mut all = |setups: &[ActionSetup]| -> Vec<ActionRun> {
            setups
                .iter()
                .map(|s| simulate(s, &self.object, &mut sensor, &mount))
                .collect()
        };
        let slides = all(&plan.slides);
        let pushes = all(&plan.pushes);
        let rotations = all(&plan.rotations);
        let test_slides = all(&plan.test_slides);
        let test_pushes = all(&plan.test_pushes);
        CampaignRuns {
            slides,
            pushes,
            rotations,
            test_slides,
            test_pushes,
        }
    }
}
