//! Hugin propagation on the compiled tree (Jensen, Lauritzen & Olesen 1990): evidence entry
//! as index masks, collect with scaled messages, and distribute.

use crate::task::bn::BnError;

use super::{JunctionTree, UNOBSERVED};
use crate::task::bn::potential::{keep_state, marginalise, multiply};

impl JunctionTree {
    /// Validate `evidence`, reset the clique potentials and mask them with it.
    pub(super) fn enter_evidence(&mut self, evidence: &[(usize, usize)]) -> Result<(), BnError> {
        for &(v, s) in evidence {
            self.check_variable(v)?;
            if s >= self.cards[v] {
                return Err(BnError::StateIndex {
                    variable: self.names[v].clone(),
                    index: s,
                    cardinality: self.cards[v],
                });
            }
        }
        // Only the evidence's own entries are read below, so resetting them is enough.
        for &(v, _) in evidence {
            self.observed[v] = UNOBSERVED;
        }
        for &(v, s) in evidence {
            let seen = self.observed[v];
            if seen != UNOBSERVED && seen != s {
                return Err(BnError::Duplicate(format!(
                    "evidence variable '{}' (given states {seen} and {s})",
                    self.names[v]
                )));
            }
            self.observed[v] = s;
        }
        self.potentials.copy_from_slice(&self.initial);
        for &(v, s) in evidence {
            let home = self.home[v];
            let range = self.cliques[home.clique].range();
            keep_state(&mut self.potentials[range], home.stride, self.cards[v], s);
        }
        Ok(())
    }

    /// Hugin collect phase towards `root`; returns `ln p(e)`, or `None` when `p(e) = 0`.
    /// Afterwards the root potential is proportional to `p(root clique, e)`.
    pub(super) fn collect(&mut self, root: usize) -> Option<f64> {
        let mut log_p = 0.0;
        for pass in &self.schedules[root] {
            let edge = &self.edges[pass.edge];
            let message = &mut self.separators[edge.range()];
            message.fill(0.0);
            let child = self.cliques[pass.child].range();
            marginalise(&self.potentials[child], edge.map_of(pass.child), message);
            let z: f64 = message.iter().sum();
            // A zero message zeroes the parent and hence the whole product: p(e) = 0.
            if z <= 0.0 || !z.is_finite() {
                return None;
            }
            let inv = 1.0 / z;
            message.iter_mut().for_each(|x| *x *= inv);
            self.scale[pass.child] = z;
            log_p += z.ln();
            let parent = self.cliques[pass.parent].range();
            multiply(
                &mut self.potentials[parent],
                edge.map_of(pass.parent),
                message,
            );
        }
        let z: f64 = self.potentials[self.cliques[root].range()].iter().sum();
        if z <= 0.0 || !z.is_finite() {
            return None;
        }
        self.scale[root] = z;
        Some(log_p + z.ln())
    }

    /// Hugin distribute phase from `root` after [`Self::collect`]: every clique potential
    /// becomes `p(clique | e)`.
    pub(super) fn distribute(&mut self, root: usize) {
        let inv = 1.0 / self.scale[root];
        self.potentials[self.cliques[root].range()]
            .iter_mut()
            .for_each(|x| *x *= inv);
        for pass in self.schedules[root].iter().rev() {
            let edge = &self.edges[pass.edge];
            let update = &mut self.scratch[..edge.sep_size];
            update.fill(0.0);
            let parent = self.cliques[pass.parent].range();
            marginalise(&self.potentials[parent], edge.map_of(pass.parent), update);
            // The child sent `old · z`; dividing by it replaces that message with the new
            // separator marginal. 0/0 := 0: the child entries under a zero are zero already.
            let z = self.scale[pass.child];
            for (u, &old) in update.iter_mut().zip(&self.separators[edge.range()]) {
                *u = if old > 0.0 { *u / (old * z) } else { 0.0 };
            }
            let child = self.cliques[pass.child].range();
            multiply(&mut self.potentials[child], edge.map_of(pass.child), update);
        }
    }
}
