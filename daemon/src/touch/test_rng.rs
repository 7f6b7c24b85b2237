//! Seeded random numbers for the touch tests: uniform and Box–Muller normal.

/// A reproducible stream (rand's SmallRng) with the few draws the tests need.
pub(crate) struct TestRng(rand::rngs::SmallRng);

impl TestRng {
    /// A stream from `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        Self(rand::SeedableRng::seed_from_u64(seed))
    }

    /// Uniform on [0, 1).
    pub(crate) fn next_f64(&mut self) -> f64 {
        rand::Rng::random(&mut self.0)
    }

    /// Uniform on [lo, hi).
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Standard normal (Box–Muller).
    pub(crate) fn normal(&mut self) -> f64 {
        let u = self.next_f64().max(1e-300);
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * self.next_f64()).cos()
    }
}
