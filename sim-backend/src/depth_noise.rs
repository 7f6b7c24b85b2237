//! Depth noise of a Kinect-like structured-light sensor.
//!
//! Axial noise grows with the square of the distance, σ(z) = 1.2 mm + 1.9 mm·(z − 0.4 m)²
//! (Nguyen, Izadi and Lovell, 3DIMPVT 2012); depth is quantised through the disparity in
//! 1/8 px steps (focal length 580 px, baseline 7.5 cm), so the step is ≈ 2.9 mm·z²; nothing
//! is returned outside 0.5–4 m or, mostly, at depth discontinuities (shadowing and mixed
//! pixels at silhouette edges).
//!
//! Each pixel's draws come from its own generator, seeded from the frame's key and the
//! pixel index, not from one stream per frame: with one stream a single pixel that turns
//! from background to robot, or onto an edge, shifted the draws of every later pixel, so a
//! renderer change in the last bits of one pixel gave a different noise image and moved
//! the VVS experiment's figures by more than the change itself.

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
    frames: SmallRng,
    frame_key: u64,
    unit: Normal<f64>,
}

impl DepthSensor {
    /// A sensor with its own random stream; call [`DepthSensor::begin_frame`] before each
    /// frame.
    pub fn new(model: DepthNoiseModel, seed: u64) -> Self {
        let mut frames = SmallRng::seed_from_u64(seed);
        Self {
            model,
            frame_key: frames.random(),
            frames,
            unit: Normal::new(0.0, 1.0).expect("unit normal"),
        }
    }

    /// Starts a new frame: fresh, independent noise for every pixel.
    pub fn begin_frame(&mut self) {
        self.frame_key = self.frames.random();
    }

    /// What the sensor returns, in millimetres (0 = nothing), for true depth `z` (m, `None`
    /// for background) at pixel `pixel` of the frame, on (`on_edge`) or off a discontinuity.
    /// The same frame, pixel and inputs always give the same value.
    pub fn measure_mm(&self, z: Option<f64>, on_edge: bool, pixel: usize) -> u16 {
        let m = self.model;
        let Some(z) = z else { return 0 };
        if !(m.min_range..=m.max_range).contains(&z) {
            return 0;
        }
        // The golden-ratio multiple spreads neighbouring pixels over the seed space; the
        // generator's seeding (SplitMix64) mixes the rest.
        let mut rng = SmallRng::seed_from_u64(
            self.frame_key ^ (pixel as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        if on_edge && rng.random::<f64>() < m.edge_dropout {
            return 0;
        }
        let noisy = z + m.sigma(z) * self.unit.sample(&mut rng);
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
            s.begin_frame();
            let xs: Vec<f64> = (0..20_000)
                .map(|i| s.measure_mm(Some(z), false, i) as f64 / 1000.0)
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
        let s = DepthSensor::new(DepthNoiseModel::KINECT, 1);
        assert_eq!(s.measure_mm(Some(0.3), false, 0), 0);
        assert_eq!(s.measure_mm(Some(4.5), false, 0), 0);
        assert_eq!(s.measure_mm(None, false, 0), 0);
        let dropped = (0..1000)
            .filter(|&i| s.measure_mm(Some(1.5), true, i) == 0)
            .count();
        assert!((700..900).contains(&dropped), "{dropped}");
    }

    #[test]
    fn a_pixel_s_noise_depends_on_that_pixel_alone_and_changes_from_frame_to_frame() {
        let mut s = DepthSensor::new(DepthNoiseModel::KINECT, 7);
        let frame = |s: &DepthSensor, edges: &[usize]| -> Vec<u16> {
            (0..2000)
                .map(|i| s.measure_mm(Some(1.5), edges.contains(&i), i))
                .collect()
        };
        let a = frame(&s, &[]);
        // Other pixels' classification (edge, background) does not touch pixel 1999's draw.
        let b = frame(&s, &[3, 500, 1000]);
        assert_eq!(a[1999], b[1999]);
        let changed = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert!(changed <= 3, "{changed} pixels changed");
        // Neighbouring pixels and successive frames draw independently: no correlation.
        let corr = |x: &[u16], y: &[u16]| {
            let pairs: Vec<(f64, f64)> = x
                .iter()
                .zip(y)
                .filter(|(a, b)| **a != 0 && **b != 0)
                .map(|(a, b)| (*a as f64, *b as f64))
                .collect();
            let n = pairs.len() as f64;
            let (mx, my) = pairs
                .iter()
                .fold((0.0, 0.0), |(p, q), (a, b)| (p + a / n, q + b / n));
            let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
            for (a, b) in &pairs {
                sxy += (a - mx) * (b - my);
                sxx += (a - mx).powi(2);
                syy += (b - my).powi(2);
            }
            sxy / (sxx * syy).sqrt()
        };
        let r_neighbour = corr(&a[..1999], &a[1..]);
        assert!(
            r_neighbour.abs() < 0.1,
            "neighbours correlate: {r_neighbour}"
        );
        s.begin_frame();
        let c = frame(&s, &[]);
        let r_frames = corr(&a, &c);
        assert!(
            r_frames.abs() < 0.1,
            "successive frames correlate: {r_frames}"
        );
    }
}
