//! The paper-D-sized task network (T with object and action features, a few v-structures):
//! queries allocate nothing, and (ignored test, run in release) how long a query takes.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Instant;

use glance::task::bn::JunctionTree;
use glance::task::bn::{Network, Variable};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Counts allocations made by the current thread while `COUNTING` is set.
struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the bookkeeping touches only const-initialised
// thread-locals, which never allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Variables: obcl(2), cvox(5), T(2), npos(16), rad(15), iC(11), aNV(5), S(2), dir(4),
/// fcon(3); v-structures at rad (T, npos), iC (T, cvox) and S (T, aNV).
fn task_network(rng: &mut SmallRng) -> Network {
    let spec: [(&str, usize, &[usize]); 10] = [
        ("obcl", 2, &[]),
        ("cvox", 5, &[0]),
        ("T", 2, &[0]),
        ("npos", 16, &[2]),
        ("rad", 15, &[2, 3]),
        ("iC", 11, &[2, 1]),
        ("aNV", 5, &[5]),
        ("S", 2, &[2, 6]),
        ("dir", 4, &[3]),
        ("fcon", 3, &[7]),
    ];
    let mut vars = Vec::new();
    let mut parents = Vec::new();
    let mut cpts = Vec::new();
    for (name, card, ps) in spec {
        let states: Vec<String> = (0..card).map(|s| format!("s{s}")).collect();
        let refs: Vec<&str> = states.iter().map(String::as_str).collect();
        vars.push(Variable::new(name, &refs));
        let rows: usize = ps.iter().map(|&p| spec[p].1).product();
        let mut cpt = Vec::new();
        for _ in 0..rows {
            let row: Vec<f64> = (0..card).map(|_| 0.05 + rng.random::<f64>()).collect();
            let sum: f64 = row.iter().sum();
            cpt.extend(row.iter().map(|x| x / sum));
        }
        parents.push(ps.to_vec());
        cpts.push(cpt);
    }
    Network::new(vars, parents, cpts).expect("hand-written network is valid")
}

/// Observed object and action features (everything but T, S, dir, fcon).
fn feature_evidence(rng: &mut SmallRng, net: &Network) -> Vec<(usize, usize)> {
    [0, 1, 3, 4, 5, 6]
        .iter()
        .map(|&v| (v, rng.random_range(0..net.cardinality(v))))
        .collect()
}

#[test]
fn queries_allocate_nothing() {
    let mut rng = SmallRng::seed_from_u64(7);
    let net = task_network(&mut rng);
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let evidence = feature_evidence(&mut rng, &net);
    let mut out = [0.0; 2];
    COUNTING.with(|c| c.set(true));
    jt.posterior(&evidence, 2, &mut out).expect("possible");
    jt.posterior(&[], 2, &mut out).expect("possible");
    let t_given_all = jt.marginals(&evidence).expect("possible")[2][0];
    let log_p = jt.log_evidence_probability(&evidence).expect("valid");
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.with(Cell::get), 0, "a query allocated");
    // The counter does see allocations (the check above could otherwise never fail).
    COUNTING.with(|c| c.set(true));
    let probe = vec![0u8; 16];
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.with(Cell::get), 1, "{probe:?}");
    jt.posterior(&evidence, 2, &mut out).expect("possible");
    assert!((out[0] - t_given_all).abs() < 1e-12);
    assert!(log_p.is_finite() && log_p < 0.0);
}

#[test]
#[ignore = "timing; run with --release -- --ignored --nocapture"]
fn query_timing() {
    let mut rng = SmallRng::seed_from_u64(11);
    let net = task_network(&mut rng);
    let t0 = Instant::now();
    let mut jt = JunctionTree::new(&net).expect("compiles");
    println!(
        "compile: {:?}; {} cliques, {} table entries",
        t0.elapsed(),
        jt.clique_count(),
        jt.table_entries()
    );
    for c in 0..jt.clique_count() {
        println!("  clique {c}: {:?}", jt.clique_variables(c));
    }
    let sets: Vec<Vec<(usize, usize)>> =
        (0..256).map(|_| feature_evidence(&mut rng, &net)).collect();
    let mut out = [0.0; 2];
    let per = time_queries("posterior p(T | 6 features)", &sets, &mut |e| {
        jt.posterior(e, 2, &mut out).expect("possible");
        out[0]
    });
    time_queries("posterior p(T | no evidence)", &sets, &mut |_| {
        jt.posterior(&[], 2, &mut out).expect("possible");
        out[0]
    });
    time_queries("marginals (all 10 variables)", &sets, &mut |e| {
        jt.marginals(e).expect("possible")[2][0]
    });
    time_queries("log p(e)", &sets, &mut |e| {
        jt.log_evidence_probability(e).expect("valid")
    });
    assert!(
        per < 20.0,
        "posterior took {per:.2} µs (target ≤ 20 µs in release)"
    );
}

/// Evidence as `(variable, state)` pairs.
type Evidence = [(usize, usize)];

/// Mean µs per call of `query` cycling through `sets`; prints a checksum so the work stays.
fn time_queries(
    label: &str,
    sets: &[Vec<(usize, usize)>],
    query: &mut dyn FnMut(&Evidence) -> f64,
) -> f64 {
    let iters = 20_000;
    let start = Instant::now();
    let mut checksum = 0.0;
    for i in 0..iters {
        checksum += query(&sets[i % sets.len()]);
    }
    let per = start.elapsed().as_secs_f64() / iters as f64 * 1e6;
    println!("{label}: {per:.2} µs/query (checksum {checksum:.3})");
    per
}
