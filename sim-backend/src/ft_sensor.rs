//! Noise, bias and quantisation of a wrist F/T sensor like the ATI Mini45 of paper B.

use rand::{Rng, SeedableRng, rngs::SmallRng};
use rand_distr::{Distribution, Normal};

/// Parameters of the sensor model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtSensorModel {
    /// White-noise σ of each force axis, N.
    pub force_noise: f64,
    /// White-noise σ of each torque axis, N·m.
    pub torque_noise: f64,
    /// σ of the constant bias drawn at start-up, N and N·m.
    pub force_bias: f64,
    /// σ of the torque bias, N·m.
    pub torque_bias: f64,
    /// Random-walk drift of the bias, per √s (thermal drift).
    pub force_drift: f64,
    /// Torque drift per √s.
    pub torque_drift: f64,
    /// Quantisation step of forces, N.
    pub force_step: f64,
    /// Quantisation step of torques, N·m.
    pub torque_step: f64,
}

impl FtSensorModel {
    /// ATI Mini45 (SI-580-20) with a 16-bit DAQ: resolution ≈ 1/16 N and 1/1000 N·m, noise
    /// about one count, bias of a fraction of a newton after power-up.
    pub const ATI_MINI45: Self = Self {
        force_noise: 0.06,
        torque_noise: 0.0012,
        force_bias: 0.4,
        torque_bias: 0.008,
        force_drift: 0.005,
        torque_drift: 0.0001,
        force_step: 1.0 / 16.0,
        torque_step: 1.0 / 1000.0,
    };

    /// A perfect sensor (no noise, bias or quantisation), for scripted tests.
    pub const IDEAL: Self = Self {
        force_noise: 0.0,
        torque_noise: 0.0,
        force_bias: 0.0,
        torque_bias: 0.0,
        force_drift: 0.0,
        torque_drift: 0.0,
        force_step: 0.0,
        torque_step: 0.0,
    };
}

/// A sensor instance with its own bias and random stream.
#[derive(Debug, Clone)]
pub struct FtSensor {
    model: FtSensorModel,
    bias: [f64; 6],
    rng: SmallRng,
    unit: Normal<f64>,
}

impl FtSensor {
    /// A sensor with bias drawn from `seed`.
    pub fn new(model: FtSensorModel, seed: u64) -> Self {
        let mut rng = SmallRng::seed_from_u64(seed);
        let unit = Normal::new(0.0, 1.0).expect("unit normal");
        let mut bias = [0.0; 6];
        for (i, b) in bias.iter_mut().enumerate() {
            let s = if i < 3 {
                model.force_bias
            } else {
                model.torque_bias
            };
            *b = s * unit.sample(&mut rng);
        }
        Self {
            model,
            bias,
            rng,
            unit,
        }
    }

    /// What the sensor reads for the true sensor-frame wrench, after `dt` seconds since the
    /// previous reading.
    pub fn read(&mut self, force: [f64; 3], torque: [f64; 3], dt: f64) -> ([f64; 3], [f64; 3]) {
        let m = self.model;
        let mut out = [0.0; 6];
        for i in 0..6 {
            let (noise, drift, step) = if i < 3 {
                (m.force_noise, m.force_drift, m.force_step)
            } else {
                (m.torque_noise, m.torque_drift, m.torque_step)
            };
            self.bias[i] += drift * dt.sqrt() * self.unit.sample(&mut self.rng);
            let truth = if i < 3 { force[i] } else { torque[i - 3] };
            let v = truth + self.bias[i] + noise * self.unit.sample(&mut self.rng);
            out[i] = if step > 0.0 {
                (v / step).round() * step
            } else {
                v
            };
        }
        ([out[0], out[1], out[2]], [out[3], out[4], out[5]])
    }

    /// A standard normal draw from the sensor's stream.
    pub fn gaussian(&mut self) -> f64 {
        self.unit.sample(&mut self.rng)
    }

    /// A uniform draw in `[lo, hi)` from the sensor's stream (shared so runs are reproducible).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.rng.random_range(lo..hi)
    }
}
