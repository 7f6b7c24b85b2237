//! Structural Hamming distance (Tsamardinos, Brown & Aliferis 2006) between DAGs and
//! between their equivalence classes. BIC is score-equivalent, so it cannot tell apart
//! DAGs with the same skeleton and v-structures (Verma & Pearl 1990); comparing CPDAGs
//! (completed partially directed acyclic graphs) counts only differences the data could
//! reveal. The CPDAG is built from the v-structures and then closed under Meek's (1995)
//! orientation rules R1–R3, which are complete when there is no background knowledge.

use crate::task::bn::BnError;

/// A partially directed graph: `arrow(i, j) && arrow(j, i)` is an undirected edge `i — j`,
/// `arrow(i, j)` alone a directed edge `i → j`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pdag {
    n: usize,
    arrow: Vec<bool>,
}

impl Pdag {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Whether `i` and `j` are joined by any edge.
    pub fn adjacent(&self, i: usize, j: usize) -> bool {
        self.arrow[i * self.n + j] || self.arrow[j * self.n + i]
    }

    /// Whether the edge `i → j` is directed (compelled in the class).
    pub fn is_directed(&self, i: usize, j: usize) -> bool {
        self.arrow[i * self.n + j] && !self.arrow[j * self.n + i]
    }

    /// Whether `i — j` is undirected (reversible in the class).
    pub fn is_undirected(&self, i: usize, j: usize) -> bool {
        self.arrow[i * self.n + j] && self.arrow[j * self.n + i]
    }

    /// Turn the undirected edge `i — j` into `i → j`; returns whether anything changed.
    fn orient(&mut self, i: usize, j: usize) -> bool {
        let changed = self.arrow[j * self.n + i];
        self.arrow[j * self.n + i] = false;
        changed
    }

    /// Edge mark of the pair `(i, j)`, `i < j`: 0 none, 1 `i → j`, 2 `j → i`, 3 undirected.
    fn mark(&self, i: usize, j: usize) -> u8 {
        u8::from(self.arrow[i * self.n + j]) | (u8::from(self.arrow[j * self.n + i]) << 1)
    }
}

/// Check that `parents` is a DAG on its own index range.
fn check(parents: &[Vec<usize>]) -> Result<(), BnError> {
    let n = parents.len();
    for (v, ps) in parents.iter().enumerate() {
        if let Some(&p) = ps.iter().find(|&&p| p >= n || p == v) {
            return Err(BnError::Shape {
                variable: format!("#{v}"),
                what: "parent index (out of range or self)",
                expected: n,
                got: p,
            });
        }
    }
    crate::task::bn::network::topological_order(parents)
        .map(|_| ())
        .map_err(|v| BnError::Cycle(format!("#{v}")))
}

/// The CPDAG (essential graph) of the DAG `parents`.
pub fn cpdag(parents: &[Vec<usize>]) -> Result<Pdag, BnError> {
    check(parents)?;
    let n = parents.len();
    let mut g = Pdag {
        n,
        arrow: vec![false; n * n],
    };
    for (v, ps) in parents.iter().enumerate() {
        for &p in ps {
            g.arrow[p * n + v] = true;
            g.arrow[v * n + p] = true;
        }
    }
    // V-structures a → v ← b with a, b not adjacent.
    for (v, ps) in parents.iter().enumerate() {
        for (k, &a) in ps.iter().enumerate() {
            for &b in &ps[k + 1..] {
                if !g.adjacent(a, b) {
                    g.orient(a, v);
                    g.orient(b, v);
                }
            }
        }
    }
    while meek_pass(&mut g) {}
    Ok(g)
}

/// One pass of Meek's rules over all undirected edges; true if something was oriented.
fn meek_pass(g: &mut Pdag) -> bool {
    let n = g.n;
    let mut changed = false;
    for a in 0..n {
        for b in 0..n {
            if a == b || !g.is_undirected(a, b) {
                continue;
            }
            // R1: c → a — b, c and b not adjacent ⇒ a → b.
            let r1 = (0..n).any(|c| g.is_directed(c, a) && !g.adjacent(c, b));
            // R2: a → c → b and a — b ⇒ a → b.
            let r2 = (0..n).any(|c| g.is_directed(a, c) && g.is_directed(c, b));
            // R3: a — c → b, a — d → b, c and d not adjacent ⇒ a → b.
            let r3 = (0..n).any(|c| {
                g.is_undirected(a, c)
                    && g.is_directed(c, b)
                    && (c + 1..n)
                        .any(|d| g.is_undirected(a, d) && g.is_directed(d, b) && !g.adjacent(c, d))
            });
            if r1 || r2 || r3 {
                changed |= g.orient(a, b);
            }
        }
    }
    changed
}

fn same_size(a: usize, b: usize) -> Result<(), BnError> {
    if a == b {
        Ok(())
    } else {
        Err(BnError::Shape {
            variable: "<graph>".into(),
            what: "node list",
            expected: a,
            got: b,
        })
    }
}

/// SHD between two DAGs on the same nodes: the number of node pairs whose connection
/// differs (missing, extra or reversed arc: one each).
pub fn shd_dag(a: &[Vec<usize>], b: &[Vec<usize>]) -> Result<usize, BnError> {
    same_size(a.len(), b.len())?;
    check(a)?;
    check(b)?;
    let n = a.len();
    let arcs = |g: &[Vec<usize>]| {
        let mut m = vec![false; n * n];
        for (v, ps) in g.iter().enumerate() {
            for &p in ps {
                m[p * n + v] = true;
            }
        }
        m
    };
    let (ma, mb) = (arcs(a), arcs(b));
    let mut d = 0;
    for i in 0..n {
        for j in i + 1..n {
            if (ma[i * n + j], ma[j * n + i]) != (mb[i * n + j], mb[j * n + i]) {
                d += 1;
            }
        }
    }
    Ok(d)
}

/// SHD between the CPDAGs of two DAGs: the number of node pairs whose edge mark (none,
/// either direction, undirected) differs. Zero iff the DAGs are Markov equivalent.
pub fn shd_cpdag(a: &[Vec<usize>], b: &[Vec<usize>]) -> Result<usize, BnError> {
    same_size(a.len(), b.len())?;
    let (ca, cb) = (cpdag(a)?, cpdag(b)?);
    let n = a.len();
    let mut d = 0;
    for i in 0..n {
        for j in i + 1..n {
            if ca.mark(i, j) != cb.mark(i, j) {
                d += 1;
            }
        }
    }
    Ok(d)
}

#[cfg(test)]
mod tests;
