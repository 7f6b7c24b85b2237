//! A discrete Bayesian network: variables with named states, a DAG given by parent sets,
//! and one conditional probability table (CPT) per variable (paper D, Eq. 3).
//!
//! CPT layout: `cpts[v][row * card(v) + state]`, where `row` is the parent configuration in
//! mixed radix over `parents[v]` in the order listed, the **last parent varying fastest**:
//! `row = Σ_j s(p_j) · Π_{k>j} card(p_k)`.

use serde::{Deserialize, Serialize};

use crate::task::bn::error::BnError;

/// A discrete variable.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Variable {
    /// Name (unique in a network).
    pub name: String,
    /// State names (at least one, unique).
    pub states: Vec<String>,
}

impl Variable {
    /// A variable with the given states.
    pub fn new(name: impl Into<String>, states: &[&str]) -> Self {
        Self {
            name: name.into(),
            states: states.iter().map(|s| (*s).to_string()).collect(),
        }
    }

    /// Number of states.
    pub fn cardinality(&self) -> usize {
        self.states.len()
    }

    /// Index of a state by name.
    pub fn state_index(&self, state: &str) -> Result<usize, BnError> {
        self.states
            .iter()
            .position(|s| s == state)
            .ok_or_else(|| BnError::UnknownState {
                variable: self.name.clone(),
                state: state.to_string(),
                known: self.states.join(", "),
            })
    }
}

/// A discrete Bayesian network (validated: acyclic, CPT shapes, rows normalised). A
/// deserialised network goes through [`Network::new`] too, so a malformed model file is an
/// error, never a network that panics later.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NetworkFile")]
pub struct Network {
    variables: Vec<Variable>,
    parents: Vec<Vec<usize>>,
    cpts: Vec<Vec<f64>>,
}

/// A network as stored, before validation.
#[derive(Deserialize)]
struct NetworkFile {
    variables: Vec<Variable>,
    parents: Vec<Vec<usize>>,
    cpts: Vec<Vec<f64>>,
}

impl TryFrom<NetworkFile> for Network {
    type Error = BnError;

    fn try_from(f: NetworkFile) -> Result<Self, BnError> {
        Network::new(f.variables, f.parents, f.cpts)
    }
}

/// Tolerance on CPT row sums.
const ROW_SUM_TOLERANCE: f64 = 1e-6;

impl Network {
    /// Build and validate a network.
    pub fn new(
        variables: Vec<Variable>,
        parents: Vec<Vec<usize>>,
        cpts: Vec<Vec<f64>>,
    ) -> Result<Self, BnError> {
        let n = variables.len();
        if n == 0 {
            return Err(BnError::Empty(
                "a network needs at least one variable".into(),
            ));
        }
        check_names(&variables)?;
        for (what, len) in [("parent list", parents.len()), ("CPT list", cpts.len())] {
            if len != n {
                return Err(BnError::Shape {
                    variable: "<network>".into(),
                    what,
                    expected: n,
                    got: len,
                });
            }
        }
        for (v, ps) in parents.iter().enumerate() {
            for &p in ps {
                if p >= n || p == v {
                    return Err(BnError::Shape {
                        variable: variables[v].name.clone(),
                        what: "parent index (out of range or self)",
                        expected: n,
                        got: p,
                    });
                }
            }
            let mut sorted = ps.clone();
            sorted.sort_unstable();
            sorted.dedup();
            if sorted.len() != ps.len() {
                return Err(BnError::Duplicate(format!(
                    "parent of '{}'",
                    variables[v].name
                )));
            }
        }
        let net = Self {
            variables,
            parents,
            cpts,
        };
        net.topological_order()?;
        for v in 0..n {
            let card = net.cardinality(v);
            let rows = net.parent_configurations(v);
            let cpt = &net.cpts[v];
            if cpt.len() != rows * card {
                return Err(BnError::Shape {
                    variable: net.variables[v].name.clone(),
                    what: "CPT",
                    expected: rows * card,
                    got: cpt.len(),
                });
            }
            for (row, chunk) in cpt.chunks_exact(card).enumerate() {
                let sum: f64 = chunk.iter().sum();
                if chunk.iter().any(|p| !p.is_finite() || *p < 0.0)
                    || (sum - 1.0).abs() > ROW_SUM_TOLERANCE
                {
                    return Err(BnError::NotNormalised {
                        variable: net.variables[v].name.clone(),
                        row,
                        sum,
                    });
                }
            }
        }
        Ok(net)
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.variables.len()
    }

    /// Always false (a network has at least one variable).
    pub fn is_empty(&self) -> bool {
        self.variables.is_empty()
    }

    /// The variables.
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// Parents of `v`, in CPT order.
    pub fn parents(&self, v: usize) -> &[usize] {
        &self.parents[v]
    }

    /// All parent sets.
    pub fn parent_sets(&self) -> &[Vec<usize>] {
        &self.parents
    }

    /// CPT of `v` (layout in the module documentation).
    pub fn cpt(&self, v: usize) -> &[f64] {
        &self.cpts[v]
    }

    /// Number of states of `v`.
    pub fn cardinality(&self, v: usize) -> usize {
        self.variables[v].cardinality()
    }

    /// Number of parent configurations (CPT rows) of `v`.
    pub fn parent_configurations(&self, v: usize) -> usize {
        self.parents[v]
            .iter()
            .map(|&p| self.cardinality(p))
            .product()
    }

    /// Index of a variable by name.
    pub fn index_of(&self, name: &str) -> Result<usize, BnError> {
        self.variables
            .iter()
            .position(|x| x.name == name)
            .ok_or_else(|| BnError::UnknownVariable(name.to_string()))
    }

    /// CPT row of `v` for a full assignment (one state index per variable).
    pub fn parent_row(&self, v: usize, assignment: &[usize]) -> usize {
        self.parents[v]
            .iter()
            .fold(0, |row, &p| row * self.cardinality(p) + assignment[p])
    }

    /// `p(v = assignment[v] | parents as in assignment)`.
    pub fn conditional(&self, v: usize, assignment: &[usize]) -> f64 {
        self.cpts[v][self.parent_row(v, assignment) * self.cardinality(v) + assignment[v]]
    }

    /// Joint probability of a full assignment (Eq. 3).
    pub fn joint_probability(&self, assignment: &[usize]) -> f64 {
        (0..self.len())
            .map(|v| self.conditional(v, assignment))
            .product()
    }

    /// A topological order (parents before children), or the cycle error.
    pub fn topological_order(&self) -> Result<Vec<usize>, BnError> {
        topological_order(&self.parents).map_err(|v| BnError::Cycle(self.variables[v].name.clone()))
    }

    /// Number of free parameters, Σ_v (card(v) − 1) · rows(v) (the BIC penalty's count).
    pub fn free_parameters(&self) -> usize {
        (0..self.len())
            .map(|v| (self.cardinality(v) - 1) * self.parent_configurations(v))
            .sum()
    }
}

/// Kahn's algorithm on parent sets; `Err(v)` names a variable on a cycle.
pub fn topological_order(parents: &[Vec<usize>]) -> Result<Vec<usize>, usize> {
    let n = parents.len();
    let mut children = vec![Vec::new(); n];
    let mut indegree = vec![0usize; n];
    for (v, ps) in parents.iter().enumerate() {
        indegree[v] = ps.len();
        for &p in ps {
            children[p].push(v);
        }
    }
    let mut order: Vec<usize> = (0..n).filter(|&v| indegree[v] == 0).collect();
    let mut head = 0;
    while head < order.len() {
        let v = order[head];
        head += 1;
        for &c in &children[v] {
            indegree[c] -= 1;
            if indegree[c] == 0 {
                order.push(c);
            }
        }
    }
    if order.len() == n {
        Ok(order)
    } else {
        Err((0..n).find(|&v| indegree[v] > 0).unwrap_or(0))
    }
}

fn check_names(variables: &[Variable]) -> Result<(), BnError> {
    let mut names = std::collections::HashSet::new();
    for v in variables {
        if !names.insert(v.name.as_str()) {
            return Err(BnError::Duplicate(v.name.clone()));
        }
        if v.states.is_empty() {
            return Err(BnError::Empty(format!(
                "variable '{}' has no states",
                v.name
            )));
        }
        let mut states = std::collections::HashSet::new();
        for s in &v.states {
            if !states.insert(s.as_str()) {
                return Err(BnError::Duplicate(format!("{} = {s}", v.name)));
            }
        }
    }
    Ok(())
}
