//! Turning parsed `probability` blocks into CPTs in the [`Network`] layout.

use crate::task::bn::{BnError, Network};

use super::{Parser, ROW_SUM_TOLERANCE, Table};

impl Parser<'_> {
    /// Build the network: one block per variable, every row given once (or by `default`),
    /// each row a distribution.
    pub(super) fn finish(self) -> Result<Network, BnError> {
        if self.variables.is_empty() {
            return Err(BnError::Parse {
                location: self.source.to_string(),
                message: "no variables declared".into(),
            });
        }
        let n = self.variables.len();
        let mut parents = vec![Vec::new(); n];
        let mut cpts = vec![Vec::new(); n];
        let mut seen = vec![false; n];
        for t in &self.tables {
            cpts[t.child] = self.cpt(t)?;
            parents[t.child] = t.parents.clone();
            seen[t.child] = true;
        }
        if let Some(v) = seen.iter().position(|s| !s) {
            let name = &self.variables[v].name;
            return Err(self.err(
                self.declared_at[v],
                format!("variable '{name}' has no probability block"),
            ));
        }
        Network::new(self.variables, parents, cpts).map_err(|e| BnError::Parse {
            location: self.source.to_string(),
            message: e.to_string(),
        })
    }

    fn check_row(&self, t: &Table, line: usize, values: &[f64]) -> Result<(), BnError> {
        let child = &self.variables[t.child];
        if values.len() != child.cardinality() {
            return Err(self.err(
                line,
                format!(
                    "'{}' has {} states but the row has {} probabilities",
                    child.name,
                    child.cardinality(),
                    values.len()
                ),
            ));
        }
        let sum: f64 = values.iter().sum();
        if values.iter().any(|p| !p.is_finite() || *p < 0.0)
            || (sum - 1.0).abs() > ROW_SUM_TOLERANCE
        {
            return Err(self.err(
                line,
                format!("row of '{}' is not a distribution (sum {sum})", child.name),
            ));
        }
        Ok(())
    }

    fn cpt(&self, t: &Table) -> Result<Vec<f64>, BnError> {
        let card = self.variables[t.child].cardinality();
        let rows: usize = t
            .parents
            .iter()
            .map(|&p| self.variables[p].cardinality())
            .product();
        if t.is_table {
            if !t.parents.is_empty() {
                return Err(self.err(
                    t.line,
                    "'table' with parents is not supported: list one row per parent configuration",
                ));
            }
            if t.rows.len() != 1 || t.default.is_some() {
                return Err(self.err(
                    t.line,
                    "a parentless variable needs exactly one 'table' line",
                ));
            }
        }
        let mut cpt = vec![0.0; rows * card];
        let mut given: Vec<Option<usize>> = vec![None; rows];
        for (line, key, values) in &t.rows {
            self.check_row(t, *line, values)?;
            let row = self.row_of(t, *line, key)?;
            if let Some(first) = given[row] {
                return Err(self.err(
                    *line,
                    format!(
                        "row ({}) is given twice (first on line {first})",
                        key.join(", ")
                    ),
                ));
            }
            given[row] = Some(*line);
            cpt[row * card..(row + 1) * card].copy_from_slice(values);
        }
        if let Some((line, values)) = &t.default {
            self.check_row(t, *line, values)?;
        }
        for (row, g) in given.iter().enumerate() {
            if g.is_none() {
                match &t.default {
                    Some((_, values)) => cpt[row * card..(row + 1) * card].copy_from_slice(values),
                    None => {
                        let child = &self.variables[t.child].name;
                        return Err(self.err(
                            t.line,
                            format!(
                                "'{child}': no row for parent states ({})",
                                self.row_key(t, row)
                            ),
                        ));
                    }
                }
            }
        }
        Ok(cpt)
    }

    /// CPT row of a row key (parent state names in the block's parent order).
    fn row_of(&self, t: &Table, line: usize, key: &[String]) -> Result<usize, BnError> {
        if key.len() != t.parents.len() {
            return Err(self.err(
                line,
                format!(
                    "row key has {} states but there are {} parents",
                    key.len(),
                    t.parents.len()
                ),
            ));
        }
        let mut row = 0;
        for (&p, state) in t.parents.iter().zip(key) {
            let var = &self.variables[p];
            let s = var
                .state_index(state)
                .map_err(|e| self.err(line, e.to_string()))?;
            row = row * var.cardinality() + s;
        }
        Ok(row)
    }

    /// Parent state names of a CPT row, for messages.
    fn row_key(&self, t: &Table, mut row: usize) -> String {
        let mut names = Vec::with_capacity(t.parents.len());
        for &p in t.parents.iter().rev() {
            let var = &self.variables[p];
            names.push(var.states[row % var.cardinality()].clone());
            row /= var.cardinality();
        }
        names.reverse();
        names.join(", ")
    }
}
