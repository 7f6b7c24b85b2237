//! Hand-built networks (chain, forest, ASIA), error cases and query independence, checked
//! against brute-force enumeration of the joint.

use crate::task::bn::{BnError, Network, Variable};

use super::JunctionTree;

/// `p(e)` and every `p(v | e)` by summing the joint over all full assignments.
pub(super) struct Brute {
    pub p_e: f64,
    pub marginals: Vec<Vec<f64>>,
}

pub(super) fn brute(net: &Network, evidence: &[(usize, usize)]) -> Brute {
    let n = net.len();
    let mut marginals: Vec<Vec<f64>> = (0..n).map(|v| vec![0.0; net.cardinality(v)]).collect();
    let mut p_e = 0.0;
    let mut a = vec![0usize; n];
    loop {
        if evidence.iter().all(|&(v, s)| a[v] == s) {
            let p = net.joint_probability(&a);
            p_e += p;
            for (m, &s) in marginals.iter_mut().zip(&a) {
                m[s] += p;
            }
        }
        // Odometer over all assignments.
        let mut k = 0;
        while k < n {
            a[k] += 1;
            if a[k] < net.cardinality(k) {
                break;
            }
            a[k] = 0;
            k += 1;
        }
        if k == n {
            break;
        }
    }
    if p_e > 0.0 {
        for m in &mut marginals {
            m.iter_mut().for_each(|x| *x /= p_e);
        }
    }
    Brute { p_e, marginals }
}

/// Check posterior, marginals, p(e) and ln p(e) against brute force to `tol`.
pub(super) fn assert_matches_brute(
    jt: &mut JunctionTree,
    net: &Network,
    evidence: &[(usize, usize)],
    tol: f64,
) {
    let want = brute(net, evidence);
    let p_e = jt.evidence_probability(evidence).expect("valid evidence");
    assert!((p_e - want.p_e).abs() <= tol, "p(e) {p_e} vs {}", want.p_e);
    let log_p = jt
        .log_evidence_probability(evidence)
        .expect("valid evidence");
    if want.p_e == 0.0 {
        assert_eq!(log_p, f64::NEG_INFINITY);
        assert_eq!(jt.marginals(evidence), Err(BnError::ImpossibleEvidence));
        let mut out = vec![0.0; net.cardinality(0)];
        assert_eq!(
            jt.posterior(evidence, 0, &mut out),
            Err(BnError::ImpossibleEvidence)
        );
        return;
    }
    assert!((log_p - want.p_e.ln()).abs() <= 1e-10, "ln p(e) {log_p}");
    for v in 0..net.len() {
        let mut out = vec![0.0; net.cardinality(v)];
        jt.posterior(evidence, v, &mut out)
            .expect("possible evidence");
        for (got, w) in out.iter().zip(&want.marginals[v]) {
            assert!(
                (got - w).abs() <= tol,
                "var {v}: {out:?} vs {:?}",
                want.marginals[v]
            );
        }
    }
    let all = jt.marginals(evidence).expect("possible evidence");
    for (v, m) in all.iter().enumerate() {
        for (got, w) in m.iter().zip(&want.marginals[v]) {
            assert!(
                (got - w).abs() <= tol,
                "marginal {v}: {m:?} vs {:?}",
                want.marginals[v]
            );
        }
    }
}

fn binary(name: &str) -> Variable {
    Variable::new(name, &["yes", "no"])
}

/// ASIA (Lauritzen & Spiegelhalter 1988): asia, tub, smoke, lung, bronc, either, xray, dysp.
pub(super) fn asia() -> Network {
    let names = [
        "asia", "tub", "smoke", "lung", "bronc", "either", "xray", "dysp",
    ];
    let parents = vec![
        vec![],
        vec![0],
        vec![],
        vec![2],
        vec![2],
        vec![3, 1],
        vec![5],
        vec![4, 5],
    ];
    let cpts = vec![
        vec![0.01, 0.99],
        vec![0.05, 0.95, 0.01, 0.99],
        vec![0.5, 0.5],
        vec![0.1, 0.9, 0.01, 0.99],
        vec![0.6, 0.4, 0.3, 0.7],
        // either = lung OR tub (deterministic); rows (lung, tub) = yy, yn, ny, nn.
        vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0],
        vec![0.98, 0.02, 0.05, 0.95],
        // rows (bronc, either) = yy, yn, ny, nn.
        vec![0.9, 0.1, 0.8, 0.2, 0.7, 0.3, 0.1, 0.9],
    ];
    Network::new(names.iter().map(|n| binary(n)).collect(), parents, cpts).expect("valid ASIA")
}

#[test]
fn asia_prior_marginals_match_published_values() {
    let net = asia();
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let m = jt.marginals(&[]).expect("no evidence is possible");
    // Prior p(v = yes) from Lauritzen & Spiegelhalter (1988), exact to the digits given.
    let published = [
        (1, 0.0104),
        (3, 0.055),
        (4, 0.45),
        (5, 0.064828),
        (6, 0.11029004),
        (7, 0.4359706),
    ];
    for (v, p) in published {
        assert!(
            (m[v][0] - p).abs() < 1e-9,
            "{}: {} vs {p}",
            net.variables()[v].name,
            m[v][0]
        );
    }
    // The moral graph has loops (smoke-lung-either-dysp-bronc), so some clique has 3 variables.
    assert!((0..jt.clique_count()).any(|c| jt.clique_variables(c).len() == 3));
}

#[test]
fn asia_matches_brute_force_under_many_evidence_sets() {
    let net = asia();
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let sets: [&[(usize, usize)]; 7] = [
        &[],
        &[(0, 0), (7, 0)],
        &[(6, 0), (2, 1)],
        &[(5, 1), (7, 0), (6, 1)],
        &[(0, 0), (2, 0), (6, 0), (7, 1), (4, 0)],
        &[(0, 1), (1, 1), (2, 1), (3, 1), (4, 1), (5, 1), (6, 1)],
        &[
            (0, 0),
            (1, 0),
            (2, 0),
            (3, 0),
            (4, 0),
            (5, 0),
            (6, 0),
            (7, 0),
        ],
    ];
    for e in sets {
        assert_matches_brute(&mut jt, &net, e, 1e-12);
    }
}

#[test]
fn asia_contradiction_with_deterministic_or_is_impossible() {
    let net = asia();
    let mut jt = JunctionTree::new(&net).expect("compiles");
    // lung = yes but either = no contradicts either = lung OR tub.
    let e = [(3, 0), (5, 1)];
    assert_eq!(jt.marginals(&e), Err(BnError::ImpossibleEvidence));
    let mut out = [0.0; 2];
    assert_eq!(
        jt.posterior(&e, 7, &mut out),
        Err(BnError::ImpossibleEvidence)
    );
    assert_eq!(
        jt.posterior(&e, 3, &mut out),
        Err(BnError::ImpossibleEvidence)
    );
    assert_eq!(jt.evidence_probability(&e), Ok(0.0));
    assert_eq!(jt.log_evidence_probability(&e), Ok(f64::NEG_INFINITY));
    // Zeros in the CPT must not poison later queries (Hugin's 0/0 := 0 convention).
    assert_matches_brute(&mut jt, &net, &[(5, 1)], 1e-12);
}

#[test]
fn chain_posterior_by_bayes_rule() {
    // a -> b -> c, binary; observe c, query a.
    let net = Network::new(
        vec![binary("a"), binary("b"), binary("c")],
        vec![vec![], vec![0], vec![1]],
        vec![
            vec![0.3, 0.7],
            vec![0.9, 0.1, 0.2, 0.8],
            vec![0.6, 0.4, 0.05, 0.95],
        ],
    )
    .expect("valid chain");
    let mut jt = JunctionTree::new(&net).expect("compiles");
    assert_eq!(jt.clique_count(), 2);
    let mut out = [0.0; 2];
    jt.posterior(&[(2, 0)], 0, &mut out).expect("possible");
    // p(c=y | a) = Σ_b p(b|a) p(c=y|b).
    let like = [0.9 * 0.6 + 0.1 * 0.05, 0.2 * 0.6 + 0.8 * 0.05];
    let p_e = 0.3 * like[0] + 0.7 * like[1];
    assert!((out[0] - 0.3 * like[0] / p_e).abs() < 1e-15);
    assert!((jt.evidence_probability(&[(2, 0)]).expect("valid") - p_e).abs() < 1e-15);
    assert_matches_brute(&mut jt, &net, &[(2, 1)], 1e-12);
}

#[test]
fn disconnected_network_keeps_components_independent() {
    // Component 1: a -> b. Component 2: c -> d <- e (a v-structure). Evidence on one
    // component must leave the other's marginals at their priors, and p(e) factorises.
    let tri = |name: &str| Variable::new(name, &["0", "1", "2"]);
    let net = Network::new(
        vec![binary("a"), tri("b"), binary("c"), tri("d"), binary("e")],
        vec![vec![], vec![0], vec![], vec![2, 4], vec![]],
        vec![
            vec![0.25, 0.75],
            vec![0.1, 0.2, 0.7, 0.5, 0.4, 0.1],
            vec![0.6, 0.4],
            vec![0.2, 0.3, 0.5, 0.1, 0.1, 0.8, 0.3, 0.3, 0.4, 0.9, 0.05, 0.05],
            vec![0.35, 0.65],
        ],
    )
    .expect("valid forest");
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let prior: Vec<Vec<f64>> = jt.marginals(&[]).expect("possible").to_vec();
    let post = jt.marginals(&[(1, 2)]).expect("possible").to_vec();
    for v in 2..5 {
        for (p, q) in post[v].iter().zip(&prior[v]) {
            assert!((p - q).abs() < 1e-15, "component 2 moved: {v}");
        }
    }
    let pb = jt.evidence_probability(&[(1, 2)]).expect("valid");
    let pd = jt.evidence_probability(&[(3, 0)]).expect("valid");
    let both = jt.evidence_probability(&[(1, 2), (3, 0)]).expect("valid");
    assert!((both - pb * pd).abs() < 1e-15);
    for e in [
        &[][..],
        &[(3, 1)],
        &[(1, 0), (4, 1)],
        &[(0, 1), (3, 2), (4, 0)],
    ] {
        assert_matches_brute(&mut jt, &net, e, 1e-12);
    }
}

#[test]
fn single_variable_network() {
    let net = Network::new(vec![binary("x")], vec![vec![]], vec![vec![0.2, 0.8]]).expect("ok");
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let mut out = [0.0; 2];
    jt.posterior(&[], 0, &mut out).expect("possible");
    assert_eq!(out, [0.2, 0.8]);
    jt.posterior(&[(0, 1)], 0, &mut out).expect("possible");
    assert_eq!(out, [0.0, 1.0]);
    assert!((jt.evidence_probability(&[(0, 1)]).expect("valid") - 0.8).abs() < 1e-16);
}

#[test]
fn log_evidence_does_not_underflow_on_a_long_chain() {
    // 300 binary variables in a chain, all observed in state 0 with p = 0.01 each:
    // p(e) = 1e-600 underflows f64, ln p(e) = 300 ln 0.01 does not.
    let n = 300;
    let vars: Vec<Variable> = (0..n).map(|i| binary(&format!("x{i}"))).collect();
    let parents: Vec<Vec<usize>> = (0..n)
        .map(|i| if i == 0 { vec![] } else { vec![i - 1] })
        .collect();
    let cpts: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            if i == 0 {
                vec![0.01, 0.99]
            } else {
                vec![0.01, 0.99, 0.99, 0.01]
            }
        })
        .collect();
    let net = Network::new(vars, parents, cpts).expect("valid chain");
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let evidence: Vec<(usize, usize)> = (0..n).map(|v| (v, 0)).collect();
    let log_p = jt.log_evidence_probability(&evidence).expect("valid");
    let want = n as f64 * 0.01f64.ln();
    assert!(
        (log_p - want).abs() < 1e-9 * want.abs(),
        "{log_p} vs {want}"
    );
    // With the middle variable free its posterior is still well defined:
    // p(x150 = 0 | rest) ∝ p(0|0)·p(0|0) = 1e-4 vs p(1|0)·p(0|1) = 0.99².
    let mut out = [0.0; 2];
    let partial: Vec<(usize, usize)> = evidence.iter().copied().filter(|e| e.0 != 150).collect();
    jt.posterior(&partial, 150, &mut out).expect("possible");
    let w = 1e-4 / (1e-4 + 0.99f64 * 0.99);
    assert!((out[0] - w).abs() < 1e-12, "{out:?}");
}

#[test]
fn calibrated_cliques_are_normalised_and_agree_on_separators() {
    // After collect + distribute every clique potential is p(C | e): it sums to one, and two
    // neighbouring cliques give the same separator marginal (the tree is calibrated).
    let net = asia();
    let mut jt = JunctionTree::new(&net).expect("compiles");
    jt.marginals(&[(7, 0), (6, 1), (0, 0)]).expect("possible");
    for c in &jt.cliques {
        let sum: f64 = jt.potentials[c.range()].iter().sum();
        assert!((sum - 1.0).abs() < 1e-12, "clique sums to {sum}");
    }
    for e in &jt.edges {
        let (mut from_a, mut from_b) = (vec![0.0; e.sep_size], vec![0.0; e.sep_size]);
        let pa = &jt.potentials[jt.cliques[e.a].range()];
        let pb = &jt.potentials[jt.cliques[e.b].range()];
        crate::task::bn::potential::marginalise(pa, &e.map_a, &mut from_a);
        crate::task::bn::potential::marginalise(pb, &e.map_b, &mut from_b);
        for (x, y) in from_a.iter().zip(&from_b) {
            assert!(
                (x - y).abs() < 1e-12,
                "separator marginals {from_a:?} vs {from_b:?}"
            );
        }
    }
}
