//! Gaussian-mixture discretisation of a (low-dimensional) continuous variable: the second
//! step of paper D's two-step scheme (Sec. III-B, Eq. 4) — after Kernel PCA, a mixture with
//! M components is fitted and each value is mapped to its MAP component, giving the
//! discrete states `0..M` the Bayesian network is learned on. M itself is chosen by
//! cross-validation (paper D, Sec. V-3) outside this type.

use crate::task::bn::Variable;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::task::select::error::{FeatureError, check_rows};
use crate::task::select::gmm::{Gmm, GmmParams};

/// A fitted discretiser; serialisable so a trained model file can carry it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GmmDiscretiser {
    gmm: Gmm,
}

impl GmmDiscretiser {
    /// Fit a mixture with `params.k` states on `x` (row-major `n × d`).
    pub fn fit<R: Rng + ?Sized>(
        x: &[f64],
        d: usize,
        params: &GmmParams,
        rng: &mut R,
    ) -> Result<Self, FeatureError> {
        Ok(Self {
            gmm: Gmm::fit_with(x, d, params, rng)?,
        })
    }

    /// Wrap an already fitted mixture.
    pub fn from_gmm(gmm: Gmm) -> Self {
        Self { gmm }
    }

    /// The state (MAP component) of one value of dimension [`Self::dim`].
    pub fn state(&self, x: &[f64]) -> Result<u32, FeatureError> {
        let s = self.gmm.predict(x)?;
        Ok(u32::try_from(s).expect("component count came from a usize k that fits memory"))
    }

    /// States of every row of `x` (row-major `n × d`): a [`crate::task::bn::DiscreteData`] column.
    pub fn discretise(&self, x: &[f64]) -> Result<Vec<u32>, FeatureError> {
        check_rows(x, self.dim(), "discretiser input")?;
        x.chunks_exact(self.dim()).map(|p| self.state(p)).collect()
    }

    /// Number of states M.
    pub fn states(&self) -> usize {
        self.gmm.components()
    }

    /// Dimension of the values.
    pub fn dim(&self) -> usize {
        self.gmm.dim()
    }

    /// The underlying mixture.
    pub fn gmm(&self) -> &Gmm {
        &self.gmm
    }

    /// A discrete variable named `name` with states `c0 … c{M−1}` matching [`Self::state`].
    pub fn variable(&self, name: &str) -> Variable {
        Variable {
            name: name.to_string(),
            states: (0..self.states()).map(|s| format!("c{s}")).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::task::bn::DiscreteData;
    use rand::SeedableRng;
    use rand::rngs::SmallRng;

    use super::*;

    #[test]
    fn maps_clusters_to_ordered_states_and_survives_serde() {
        // Three 1-D clusters, fitted in shuffled order: states still follow the means.
        let centres = [7.0, -4.0, 1.0];
        let x: Vec<f64> = (0..300)
            .map(|i| centres[i % 3] + 0.1 * ((i * 37 % 11) as f64 - 5.0) / 5.0)
            .collect();
        let mut rng = SmallRng::seed_from_u64(9);
        let params = GmmParams {
            k: 3,
            ..GmmParams::default()
        };
        let disc = GmmDiscretiser::fit(&x, 1, &params, &mut rng).unwrap();
        assert_eq!(disc.states(), 3);
        assert_eq!(disc.state(&[-4.2]).unwrap(), 0);
        assert_eq!(disc.state(&[0.9]).unwrap(), 1);
        assert_eq!(disc.state(&[7.3]).unwrap(), 2);
        let col = disc.discretise(&x).unwrap();
        let expect: Vec<u32> = (0..300).map(|i| [2, 0, 1][i % 3]).collect();
        assert_eq!(col, expect);
        // The column fits a DiscreteData with the discretiser's variable.
        let data = DiscreteData::new(vec![disc.variable("rad")], vec![col]).unwrap();
        assert_eq!(data.cardinality(0), 3);

        let json = serde_json::to_string(&disc).unwrap();
        let back: GmmDiscretiser = serde_json::from_str(&json).unwrap();
        assert_eq!(back.discretise(&x).unwrap(), expect);
        assert!(disc.discretise(&[1.0, f64::INFINITY]).is_err());
    }
}
