//! A fully observed discrete dataset, stored by column.

use crate::task::bn::error::BnError;
use crate::task::bn::network::Variable;

/// Rows of state indices for a set of discrete variables, stored column-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteData {
    variables: Vec<Variable>,
    columns: Vec<Vec<u32>>,
    rows: usize,
}

impl DiscreteData {
    /// Build from columns (one per variable, equal lengths, indices below cardinality).
    pub fn new(variables: Vec<Variable>, columns: Vec<Vec<u32>>) -> Result<Self, BnError> {
        if variables.len() != columns.len() {
            return Err(BnError::Shape {
                variable: "<dataset>".into(),
                what: "column list",
                expected: variables.len(),
                got: columns.len(),
            });
        }
        let rows = columns.first().map_or(0, Vec::len);
        for (v, col) in variables.iter().zip(&columns) {
            if col.len() != rows {
                return Err(BnError::Shape {
                    variable: v.name.clone(),
                    what: "column",
                    expected: rows,
                    got: col.len(),
                });
            }
            if let Some(&bad) = col.iter().find(|&&s| s as usize >= v.cardinality()) {
                return Err(BnError::StateIndex {
                    variable: v.name.clone(),
                    index: bad as usize,
                    cardinality: v.cardinality(),
                });
            }
        }
        Ok(Self {
            variables,
            columns,
            rows,
        })
    }

    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of variables.
    pub fn width(&self) -> usize {
        self.variables.len()
    }

    /// The variables.
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// Column of variable `v`.
    pub fn column(&self, v: usize) -> &[u32] {
        &self.columns[v]
    }

    /// Number of states of `v`.
    pub fn cardinality(&self, v: usize) -> usize {
        self.variables[v].cardinality()
    }

    /// Index of a variable by name.
    pub fn index_of(&self, name: &str) -> Result<usize, BnError> {
        self.variables
            .iter()
            .position(|x| x.name == name)
            .ok_or_else(|| BnError::UnknownVariable(name.to_string()))
    }

    /// The subset of rows `rows` (e.g. a training split), same variables.
    pub fn select_rows(&self, rows: &[usize]) -> Self {
        Self {
            variables: self.variables.clone(),
            columns: self
                .columns
                .iter()
                .map(|c| rows.iter().map(|&r| c[r]).collect())
                .collect(),
            rows: rows.len(),
        }
    }

    /// The subset of variables `vars`, in that order.
    pub fn select_variables(&self, vars: &[usize]) -> Self {
        Self {
            variables: vars.iter().map(|&v| self.variables[v].clone()).collect(),
            columns: vars.iter().map(|&v| self.columns[v].clone()).collect(),
            rows: self.rows,
        }
    }
}
