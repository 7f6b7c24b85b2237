//! The continuous low-dimensional representation of every feature group (paper D,
//! Sec. V-1: kernel PCA per high-dimensional variable, Table I's low D) and its
//! discretisation into BN states (Sec. III-B, Eq. 4).

use std::collections::BTreeMap;

use super::bn::{DiscreteData, Variable};
use super::features::FeatureGroup;
use super::gate::Encoder;
use rand::SeedableRng;
use rand::rngs::SmallRng;

use super::select::FeatureError;
use super::select::discretise::GmmDiscretiser;
use super::select::gmm::GmmParams;
use super::select::kpca::{Kpca, KpcaParams};

/// Every group's low-dimensional values for a set of rows, and the projections that made
/// them.
#[derive(Debug, Clone)]
pub struct Representation {
    /// Kernel PCA per group Table I reduces (`None`: raw values kept).
    pub projections: BTreeMap<FeatureGroup, Option<Kpca>>,
    /// Per group, row-major n × low-D values.
    pub values: BTreeMap<FeatureGroup, Vec<f64>>,
    /// Object class values seen (sorted), the states of `obcl`.
    pub classes: Vec<f64>,
    /// Rows.
    pub rows: usize,
}

impl Representation {
    /// Fits the projections on `raw` (rows of [`glance_ipc::GRASP_FEATURES`] values; no
    /// labels are used) and represents every row.
    pub fn fit(raw: &[Vec<f64>], kpca_fit: usize, seed: u64) -> Result<Self, FeatureError> {
        let mut projections = BTreeMap::new();
        let mut values = BTreeMap::new();
        for g in FeatureGroup::ALL {
            let r = g.range();
            let flat: Vec<f64> = raw
                .iter()
                .flat_map(|row| row[r.clone()].iter().copied())
                .collect();
            if g.reduced_dim() < g.raw_dim() {
                let params = KpcaParams {
                    components: g.reduced_dim(),
                    max_fit: kpca_fit,
                    seed: seed ^ (g as u64 + 1),
                    ..KpcaParams::default()
                };
                let k = Kpca::fit(&flat, g.raw_dim(), &params)?;
                let mut low = vec![0.0; raw.len() * g.reduced_dim()];
                for (row, out) in raw.iter().zip(low.chunks_exact_mut(g.reduced_dim())) {
                    k.project_into(&row[r.clone()], out)?;
                }
                values.insert(g, low);
                projections.insert(g, Some(k));
            } else {
                values.insert(g, flat);
                projections.insert(g, None);
            }
        }
        let mut classes: Vec<f64> = raw
            .iter()
            .map(|r| r[FeatureGroup::Obcl.range().start])
            .collect();
        classes.sort_by(f64::total_cmp);
        classes.dedup();
        Ok(Self {
            projections,
            values,
            classes,
            rows: raw.len(),
        })
    }

    /// Low-D values of `group` for row `i`.
    pub fn row(&self, group: FeatureGroup, i: usize) -> &[f64] {
        let d = self.dim(group);
        &self.values[&group][i * d..(i + 1) * d]
    }

    /// Low dimension of `group`.
    pub fn dim(&self, group: FeatureGroup) -> usize {
        if group == FeatureGroup::Obcl {
            1
        } else {
            group.reduced_dim()
        }
    }

    /// Continuous input rows for a classifier over `groups` (the object class as its raw
    /// value), for the rows `rows`.
    pub fn design(&self, groups: &[FeatureGroup], rows: &[usize]) -> Vec<Vec<f64>> {
        rows.iter()
            .map(|&i| {
                groups
                    .iter()
                    .flat_map(|&g| self.row(g, i).iter().copied())
                    .collect()
            })
            .collect()
    }

    /// The encoder of `group` with `states` mixture components, fitted on all rows (the
    /// discretisation uses no labels).
    pub fn encoder(
        &self,
        group: FeatureGroup,
        states: usize,
        starts: usize,
        seed: u64,
    ) -> Result<Encoder, FeatureError> {
        if group == FeatureGroup::Obcl {
            return Ok(Encoder::Categorical {
                values: self.classes.clone(),
            });
        }
        let params = GmmParams {
            k: states,
            starts,
            // EM with many components converges slowly; states only need a stable
            // partition, not the last digit of the likelihood.
            max_iter: 100,
            tol: 1e-5,
            ..GmmParams::default()
        };
        let mut rng = SmallRng::seed_from_u64(seed ^ ((group as u64 + 1) << 32));
        let discretiser =
            GmmDiscretiser::fit(&self.values[&group], self.dim(group), &params, &mut rng)?;
        Ok(Encoder::Continuous {
            projection: self.projections[&group].clone().map(Box::new),
            discretiser: Box::new(discretiser),
        })
    }

    /// The discrete dataset: node 0 the task label (`false`, `true`), then one node per
    /// group with its encoder's states, for the rows `rows`.
    pub fn discrete(
        &self,
        labels: &[bool],
        groups: &[(FeatureGroup, &Encoder)],
        rows: &[usize],
    ) -> Result<DiscreteData, super::gate::GateError> {
        let mut variables = vec![Variable::new("T", &["false", "true"])];
        let mut columns = vec![
            rows.iter()
                .map(|&i| u32::from(labels[i]))
                .collect::<Vec<u32>>(),
        ];
        for &(g, enc) in groups {
            let states: Vec<String> = (0..enc.states()).map(|s| format!("s{s}")).collect();
            variables.push(Variable {
                name: g.name().to_string(),
                states,
            });
            let column = rows
                .iter()
                .map(|&i| enc.state(g, self.row(g, i)).map(|s| s as u32))
                .collect::<Result<Vec<u32>, _>>()?;
            columns.push(column);
        }
        Ok(DiscreteData::new(variables, columns)?)
    }
}
