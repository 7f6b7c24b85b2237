//! Depth noise of a Kinect-like structured-light sensor.
//!
//! Axial noise grows with the square of the distance, σ(z) = 1.2 mm + 1.9 mm·(z − 0.4 m)²
//! (Nguyen, Izadi and Lovell, 3DIMPVT 2012); depth is quantised through the disparity in
//! 1/8 px steps (focal length 580 px, baseline 7.5 cm), so the step is ≈ 2.9 mm·z²; nothing
//! is returned outside 0.5–4 m or, mostly, at depth discontinuities (shadowing and mixed
//! pixels at silhouette edges).

use rand::{Rng, SeedableRng, rngs::SmallRng};
use rand_distr::{Distribution, Normal};

/// Parameters of the depth sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthNoiseModel {
    /// Constant part of σ(z), m.
    pub sigma_0: f64,
    /// Quadratic part of σ(z), m per m².
    pub sigma_2: f64,
    /// Focal length × baseline of the disparity, px·m.
    pub focal_baseline: f64,
    /// Disparity quantisation, px.
    pub disparity_step: f64,
    /// Minimum range, m.
    pub min_range: f64,
    /// Maximum range, m.
    pub max_range: f64,
    /// Probability that a pixel on a depth or silhouette edge returns nothing.
    pub edge_dropout: f64,
}

impl DepthNoiseModel {
    /// Kinect v1.
    pub const KINECT: Self = Self {
        sigma_0: 0.0012,
        sigma_2: 0.0019,
        focal_baseline: 580.0 * 0.075,
        disparity_step: 0.125,
        min_range: 0.5,
        max_range: 4.0,
        edge_dropout: 0.8,
    };

    /// σ of the axial noise at depth `z`, m.
    pub fn sigma(&self, z: f64) -> f64 {
        self.sigma_0 + self.sigma_2 * (z - 0.4).powi(2)
    }

    /// `z` quantised through the disparity.
    pub fn quantise(&self, z: f64) -> f64 {
        let d = self.focal_baseline / z;
        let dq = (d / self.disparity_step).round() * self.disparity_step;
        self.focal_baseline / dq
    }
}

/// A seeded depth sensor.
#[derive(Debug, Clone)]
pub struct DepthSensor {
    model: DepthNoiseModel,
    rng: SmallRng,
    unit: Normal<f64>,
}

impl DepthSensor {
    /// A sensor with its own random stream.
    pub fn new(model: DepthNoiseModel, seed: u64) -> Self {
        Self {
            model,
            rng: SmallRng::seed_from_u64(seed),
            unit: Normal::new(0.0, 1.0).expect("unit normal"),
        }
    }

    /// What the sensor returns, in millimetres (0 = nothing), for true depth `z` (m, `None`
    /// for background) at a pixel that is (`on_edge`) or is not on a discontinuity.
    pub fn measure_mm(&mut self, z: Option<f64>, on_edge: bool) -> u16 {
        let m = self.model;
        let Some(z) = z else { return 0 };
        if !(m.min_range..=m.max_range).contains(&z) {
            return 0;
        }
        if on_edge && self.rng.random::<f64>() < m.edge_dropout {
            return 0;
        }
        let noisy = z + m.sigma(z) * self.unit.sample(&mut self.rng);
        let q = m.quantise(noisy.max(m.min_range));
        (q * 1000.0).round().clamp(1.0, u16::MAX as f64) as u16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_grows_with_distance_squared_and_is_unbiased() {
        let mut s = DepthSensor::new(DepthNoiseModel::KINECT, 3);
        for z in [1.0, 2.0, 3.0] {
            let xs: Vec<f64> = (0..20_000)
                .map(|_| s.measure_mm(Some(z), false) as f64 / 1000.0)
                .collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
            let expect = DepthNoiseModel::KINECT.sigma(z);
            // Quantisation adds step²/12 of variance.
            let step = z * z
                / (DepthNoiseModel::KINECT.focal_baseline / DepthNoiseModel::KINECT.disparity_step);
            let total = (expect * expect + step * step / 12.0).sqrt();
            assert!((mean - z).abs() < 0.2 * total + 0.001, "z {z}: mean {mean}");
            assert!(
                (sd - total).abs() < 0.15 * total,
                "z {z}: sd {sd} vs {total}"
            );
        }
    }

    #[test]
    fn quantisation_step_is_about_2_9_mm_z_squared() {
        let m = DepthNoiseModel::KINECT;
        for z in [1.0f64, 2.0, 3.5] {
            let (a, b) = (m.quantise(z), m.quantise(z + 0.5 * 0.00287 * z * z + 1e-4));
            let step = (b - a).abs().max(m.quantise(z + 0.00287 * z * z) - a);
            assert!(
                (step / (z * z) - 0.00287).abs() < 0.0005,
                "z {z}: step {step}"
            );
        }
    }

    #[test]
    fn out_of_range_background_and_most_edges_return_nothing() {
        let mut s = DepthSensor::new(DepthNoiseModel::KINECT, 1);
        assert_eq!(s.measure_mm(Some(0.3), false), 0);
        assert_eq!(s.measure_mm(Some(4.5), false), 0);
        assert_eq!(s.measure_mm(None, false), 0);
        let dropped = (0..1000)
            .filter(|_| s.measure_mm(Some(1.5), true) == 0)
            .count();
        assert!((700..900).contains(&dropped), "{dropped}");
    }
}
