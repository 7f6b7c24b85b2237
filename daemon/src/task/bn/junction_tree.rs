//! Exact inference in a discrete Bayesian network by the junction tree algorithm (paper D,
//! Section III-C and Eq. 5; Lauritzen & Spiegelhalter 1988), with Hugin propagation
//! (Jensen, Lauritzen & Olesen 1990).
//!
//! Why Hugin rather than Shafer–Shenoy: Hugin keeps one potential per clique and per
//! separator and updates them in place, so a full calibration costs one marginalisation and
//! one multiplication per tree edge and direction, independent of clique degree; Shafer–Shenoy
//! must combine all other incoming messages for each outgoing one. Hugin's only drawback is
//! the division in the distribute phase, where `0 / 0 := 0` is exact because a zero separator
//! entry implies zero clique entries below it.
//!
//! A single-variable query only runs the collect phase, rooted at the smallest clique that
//! holds the target, since after collect the root potential is `p(root clique, e)`. Messages
//! are normalised as they are sent and their sums kept, so `ln p(e)` is a sum of logs and does
//! not underflow with many observed variables.
//!
//! All index maps and buffers are built in [`JunctionTree::new`]; queries allocate nothing.

use crate::task::bn::{BnError, Network};

use crate::task::bn::potential::{Layout, sum_onto};
use crate::task::bn::tree::{Pass, collect_schedule, spanning_tree};
use crate::task::bn::triangulate::{is_subset, maximal_cliques, moralise};

/// Cap on the total number of clique-table entries (1 GiB of `f64`), so that index maps fit
/// in `u32` and a badly connected network fails with an error instead of exhausting memory.
pub const MAX_TABLE_ENTRIES: usize = 1 << 27;

/// Marker for "no evidence" in the per-variable state buffer.
const UNOBSERVED: usize = usize::MAX;

/// A clique's table layout and where its potential lives in the flat buffers.
#[derive(Debug, Clone)]
struct Clique {
    layout: Layout,
    offset: usize,
}

impl Clique {
    fn range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.layout.size
    }
}

/// A tree edge with its separator buffer and both cliques' projection maps.
#[derive(Debug, Clone)]
struct Edge {
    a: usize,
    b: usize,
    sep_offset: usize,
    sep_size: usize,
    map_a: Vec<u32>,
    map_b: Vec<u32>,
}

impl Edge {
    fn range(&self) -> std::ops::Range<usize> {
        self.sep_offset..self.sep_offset + self.sep_size
    }

    /// Projection map of endpoint `clique` onto the separator.
    fn map_of(&self, clique: usize) -> &[u32] {
        debug_assert!(clique == self.a || clique == self.b, "not an endpoint");
        if clique == self.a {
            &self.map_a
        } else {
            &self.map_b
        }
    }
}

/// Where a variable's evidence is entered and its marginal read: the smallest clique that
/// contains it, and the variable's stride there.
#[derive(Debug, Clone, Copy)]
struct Home {
    clique: usize,
    stride: usize,
}

/// A compiled junction tree for one network, answering any evidence set exactly.
#[derive(Debug, Clone)]
pub struct JunctionTree {
    names: Vec<String>,
    cards: Vec<usize>,
    cliques: Vec<Clique>,
    edges: Vec<Edge>,
    home: Vec<Home>,
    /// Collect schedule for each possible root clique.
    schedules: Vec<Vec<Pass>>,
    /// Clique potentials before evidence: the product of the CPTs assigned to each clique.
    initial: Vec<f64>,
    /// Working clique potentials.
    potentials: Vec<f64>,
    /// Separator potentials (the normalised collect messages).
    separators: Vec<f64>,
    /// Distribute-phase message buffer (largest separator).
    scratch: Vec<f64>,
    /// Sum of each clique's outgoing collect message (the root's own sum for the root).
    scale: Vec<f64>,
    /// Observed state per variable in the current query (valid for the evidence's variables).
    observed: Vec<usize>,
    /// Output of [`JunctionTree::marginals`].
    marginals: Vec<Vec<f64>>,
}

impl JunctionTree {
    /// Compile `net`: moralise, triangulate (min-fill, ties by min weight), build the
    /// junction tree by a maximum spanning tree on separator sizes, assign each CPT to the
    /// smallest clique holding its family, and precompute every index map and buffer.
    pub fn new(net: &Network) -> Result<Self, BnError> {
        let n = net.len();
        let cards: Vec<usize> = (0..n).map(|v| net.cardinality(v)).collect();
        let sets = maximal_cliques(&moralise(net.parent_sets()), &cards);
        let tree_edges = spanning_tree(&sets);

        let mut cliques = Vec::with_capacity(sets.len());
        let mut total = 0usize;
        for set in &sets {
            let layout = Layout::new(set, &cards).ok_or_else(|| too_large(usize::MAX))?;
            let offset = total;
            total = total.saturating_add(layout.size);
            if total > MAX_TABLE_ENTRIES {
                return Err(too_large(total));
            }
            cliques.push(Clique { layout, offset });
        }
        let smallest_holding = |vars: &[usize]| -> usize {
            (0..sets.len())
                .filter(|&c| is_subset(vars, &sets[c]))
                .min_by_key(|&c| cliques[c].layout.size)
                .expect("triangulating the moral graph puts every family in some clique")
        };

        let mut initial = vec![1.0; total];
        for v in 0..n {
            let mut family = net.parents(v).to_vec();
            family.push(v);
            family.sort_unstable();
            let c = &cliques[smallest_holding(&family)];
            c.layout
                .multiply_cpt(&mut initial[c.range()], v, net.parents(v), net.cpt(v));
        }

        let mut edges = Vec::with_capacity(tree_edges.len());
        let mut sep_total = 0;
        for e in &tree_edges {
            let sep = Layout::new(&e.separator, &cards)
                .expect("a separator is no larger than its cliques");
            edges.push(Edge {
                a: e.a,
                b: e.b,
                sep_offset: sep_total,
                sep_size: sep.size,
                map_a: cliques[e.a].layout.projection_map(&sep),
                map_b: cliques[e.b].layout.projection_map(&sep),
            });
            sep_total += sep.size;
        }
        let max_sep = edges.iter().map(|e| e.sep_size).max().unwrap_or(1);

        let home = (0..n)
            .map(|v| {
                let clique = smallest_holding(&[v]);
                let layout = &cliques[clique].layout;
                let k = layout
                    .position(v)
                    .expect("the chosen clique contains the variable");
                Home {
                    clique,
                    stride: layout.strides[k],
                }
            })
            .collect();
        let schedules = (0..sets.len())
            .map(|r| collect_schedule(sets.len(), &tree_edges, r))
            .collect();

        Ok(Self {
            names: net.variables().iter().map(|v| v.name.clone()).collect(),
            marginals: cards.iter().map(|&c| vec![0.0; c]).collect(),
            observed: vec![UNOBSERVED; n],
            scale: vec![1.0; sets.len()],
            scratch: vec![0.0; max_sep],
            separators: vec![0.0; sep_total],
            potentials: initial.clone(),
            initial,
            schedules,
            home,
            edges,
            cliques,
            cards,
        })
    }

    /// Number of variables of the compiled network.
    pub fn variable_count(&self) -> usize {
        self.cards.len()
    }

    /// Number of cliques in the junction tree.
    pub fn clique_count(&self) -> usize {
        self.cliques.len()
    }

    /// Variables of clique `c` (ascending).
    pub fn clique_variables(&self, c: usize) -> &[usize] {
        &self.cliques[c].layout.vars
    }

    /// Total number of clique-table entries (the cost of one propagation pass).
    pub fn table_entries(&self) -> usize {
        self.initial.len()
    }

    /// Posterior `p(target | evidence)` into `out` (length = cardinality of `target`).
    ///
    /// `evidence` lists `(variable, state)` pairs; a variable may repeat only with the same
    /// state. Evidence on the target itself gives a one-hot vector.
    pub fn posterior(
        &mut self,
        evidence: &[(usize, usize)],
        target: usize,
        out: &mut [f64],
    ) -> Result<(), BnError> {
        self.check_variable(target)?;
        if out.len() != self.cards[target] {
            return Err(BnError::Shape {
                variable: self.names[target].clone(),
                what: "posterior output buffer",
                expected: self.cards[target],
                got: out.len(),
            });
        }
        self.enter_evidence(evidence)?;
        let home = self.home[target];
        if self.collect(home.clique).is_none() {
            return Err(BnError::ImpossibleEvidence);
        }
        if let Some(&(_, s)) = evidence.iter().find(|&&(v, _)| v == target) {
            out.fill(0.0);
            out[s] = 1.0;
            return Ok(());
        }
        let root = &self.cliques[home.clique];
        sum_onto(
            &self.potentials[root.range()],
            home.stride,
            self.cards[target],
            out,
        );
        normalise(out);
        Ok(())
    }

    /// All single-variable posteriors `p(v | evidence)`, indexed by variable (observed
    /// variables are one-hot). Runs collect and distribute once.
    pub fn marginals(&mut self, evidence: &[(usize, usize)]) -> Result<&[Vec<f64>], BnError> {
        self.enter_evidence(evidence)?;
        let root = 0;
        if self.collect(root).is_none() {
            return Err(BnError::ImpossibleEvidence);
        }
        self.distribute(root);
        for (v, out) in self.marginals.iter_mut().enumerate() {
            let home = self.home[v];
            let table = &self.potentials[self.cliques[home.clique].range()];
            sum_onto(table, home.stride, self.cards[v], out);
            normalise(out);
        }
        for &(v, s) in evidence {
            self.marginals[v].fill(0.0);
            self.marginals[v][s] = 1.0;
        }
        Ok(&self.marginals)
    }

    /// Probability of the evidence, `p(e)`; 0 for impossible evidence (not an error here,
    /// since zero is the answer asked for).
    pub fn evidence_probability(&mut self, evidence: &[(usize, usize)]) -> Result<f64, BnError> {
        Ok(self.log_evidence_probability(evidence)?.exp())
    }

    /// `ln p(e)` from scaled messages, accurate where `p(e)` itself underflows;
    /// `-inf` for impossible evidence.
    pub fn log_evidence_probability(
        &mut self,
        evidence: &[(usize, usize)],
    ) -> Result<f64, BnError> {
        self.enter_evidence(evidence)?;
        Ok(self.collect(0).unwrap_or(f64::NEG_INFINITY))
    }

    /// [`JunctionTree::posterior`] by variable and state names of `net` (the network this
    /// tree was built from). Allocates; for interactive or occasional use.
    pub fn posterior_by_name(
        &mut self,
        net: &Network,
        evidence: &[(&str, &str)],
        target: &str,
    ) -> Result<Vec<f64>, BnError> {
        if net.len() != self.names.len() {
            return Err(BnError::Shape {
                variable: "<network>".into(),
                what: "variables (not the network this tree was built from)",
                expected: self.names.len(),
                got: net.len(),
            });
        }
        let lookup = |name: &str| -> Result<usize, BnError> {
            let v = net.index_of(name)?;
            if self.names[v] == name {
                Ok(v)
            } else {
                Err(BnError::UnknownVariable(name.to_string()))
            }
        };
        let indexed = evidence
            .iter()
            .map(|&(name, state)| {
                let v = lookup(name)?;
                Ok((v, net.variables()[v].state_index(state)?))
            })
            .collect::<Result<Vec<_>, BnError>>()?;
        let t = lookup(target)?;
        let mut out = vec![0.0; self.cards[t]];
        self.posterior(&indexed, t, &mut out)?;
        Ok(out)
    }

    fn check_variable(&self, v: usize) -> Result<(), BnError> {
        if v < self.cards.len() {
            Ok(())
        } else {
            Err(BnError::UnknownVariable(format!(
                "index {v} (the network has {} variables)",
                self.cards.len()
            )))
        }
    }
}

/// Scale `x` to sum to one (its sum is positive whenever the evidence is possible).
fn normalise(x: &mut [f64]) {
    let sum: f64 = x.iter().sum();
    if sum > 0.0 {
        let inv = 1.0 / sum;
        x.iter_mut().for_each(|p| *p *= inv);
    }
}

fn too_large(got: usize) -> BnError {
    BnError::Shape {
        variable: "<junction tree>".into(),
        what: "clique tables (too many entries: the triangulated network is too dense)",
        expected: MAX_TABLE_ENTRIES,
        got,
    }
}

mod propagate;
#[cfg(test)]
mod query_tests;
#[cfg(test)]
mod random_tests;
#[cfg(test)]
mod tests;
