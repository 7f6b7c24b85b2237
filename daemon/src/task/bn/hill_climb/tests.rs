use super::*;
use crate::task::bn::BnError;
use crate::task::bn::bif::parse_bif;
use crate::task::bn::sample::sample;
use crate::task::bn::score::bic;
use crate::task::bn::shd::{shd_cpdag, shd_dag};
use crate::task::bn::testgen::random_problem;
use rand::SeedableRng;
use rand::rngs::SmallRng;
use std::time::Instant;

fn no_tabu() -> HillClimbOptions {
    HillClimbOptions {
        tabu_length: 0,
        ..HillClimbOptions::default()
    }
}

fn has_arc(parents: &[Vec<usize>], from: usize, to: usize) -> bool {
    parents[to].contains(&from)
}

/// Every DAG one add / remove / reverse away from `g` (respecting `max_parents` for the
/// node gaining a parent).
fn neighbours(g: &[Vec<usize>], max_parents: usize) -> Vec<Vec<Vec<usize>>> {
    let n = g.len();
    let mut out = Vec::new();
    for x in 0..n {
        for y in 0..n {
            if x == y {
                continue;
            }
            let mut h = g.to_vec();
            if has_arc(g, x, y) {
                h[y].retain(|&p| p != x);
                out.push(h.clone());
                if g[x].len() < max_parents {
                    h[x].push(y);
                    out.push(h);
                }
            } else if !has_arc(g, y, x) && g[y].len() < max_parents {
                h[y].push(x);
                out.push(h);
            }
        }
    }
    out.retain(|h| crate::task::bn::network::topological_order(h).is_ok());
    out
}

/// Re-apply the recorded moves to `start`, checking each against a direct BIC.
fn replay(
    data: &DiscreteData,
    start: &[Vec<usize>],
    r: &HillClimbResult,
    epsilon: f64,
) -> Vec<Vec<usize>> {
    let mut g = start.to_vec();
    let mut score = bic(data, &g).expect("a DAG");
    assert!((score - r.start_score).abs() < 1e-9 * score.abs());
    for m in &r.moves {
        match m.change {
            Move::Add { from, to } => g[to].push(from),
            Move::Remove { from, to } => g[to].retain(|&p| p != from),
            Move::Reverse { from, to } => {
                g[to].retain(|&p| p != from);
                g[from].push(to);
            }
        }
        let next = bic(data, &g).expect("moves keep the graph acyclic");
        assert!(m.delta > epsilon, "applied a move with gain {}", m.delta);
        assert!(
            (next - score - m.delta).abs() < 1e-7 * next.abs().max(1.0),
            "recorded delta is not the score change"
        );
        assert!(next > score, "score decreased");
        score = next;
    }
    assert!((score - r.score).abs() < 1e-9 * score.abs());
    for ps in &mut g {
        ps.sort_unstable();
    }
    assert_eq!(g, r.parents);
    g
}

#[test]
fn score_never_decreases_and_the_end_is_a_local_optimum() {
    let mut rng = SmallRng::seed_from_u64(21);
    for trial in 0..24 {
        let n = 3 + trial % 5;
        let (_, data) = random_problem(n, 200 + 100 * trial, &mut rng);
        let max_parents = if trial % 3 == 0 { 1 } else { usize::MAX };
        let opts = HillClimbOptions {
            max_parents: (max_parents != usize::MAX).then_some(max_parents),
            ..no_tabu()
        };
        // Random starts need reversals and removals as well as additions.
        let start = if trial % 2 == 0 {
            vec![Vec::new(); n]
        } else {
            crate::task::bn::testgen::random_dag(n, 0.5, max_parents.min(3), &mut rng)
        };
        let r = hill_climb(&data, &start, &opts).expect("valid input");
        let g = replay(&data, &start, &r, opts.epsilon);
        assert!(g.iter().all(|ps| ps.len() <= max_parents));
        for h in neighbours(&g, max_parents) {
            let s = bic(&data, &h).expect("a DAG");
            assert!(
                s <= r.score + opts.epsilon,
                "trial {trial}: neighbour {h:?} scores {s} > {}",
                r.score
            );
        }
        // With the default tabu list the score still only increases.
        let t = hill_climb(&data, &start, &HillClimbOptions::default()).expect("valid input");
        replay(&data, &start, &t, opts.epsilon);
    }
}

fn asia() -> crate::task::bn::Network {
    parse_bif(include_str!("../bif/asia.bif"), "asia.bif").expect("valid file")
}

#[test]
fn recovers_asia_up_to_equivalence() {
    let net = asia();
    let data = sample(&net, 10_000, &mut SmallRng::seed_from_u64(1));
    let r = learn_dag(&data, 0, &HillClimbOptions::default()).expect("valid input");
    let d = shd_cpdag(net.parent_sets(), &r.parents).expect("DAGs");
    assert!(d <= 2, "CPDAG SHD {d}, learned {:?}", r.parents);
    // The learned DAG fits at least as well as the truth, up to the search's resolution.
    let truth = bic(&data, net.parent_sets()).expect("a DAG");
    assert!(r.score >= truth - 15.0, "{} vs true {truth}", r.score);
    eprintln!(
        "ASIA: CPDAG SHD {d}, DAG SHD {}",
        shd_dag(net.parent_sets(), &r.parents).expect("DAGs")
    );
}

#[test]
fn required_and_forbidden_arcs_are_honoured() {
    let net = asia();
    let idx = |s: &str| net.index_of(s).expect("declared");
    let data = sample(&net, 5_000, &mut SmallRng::seed_from_u64(2));
    let (either, xray, asia_v, dysp, smoke) = (
        idx("either"),
        idx("xray"),
        idx("asia"),
        idx("dysp"),
        idx("smoke"),
    );
    let opts = HillClimbOptions {
        forbidden: vec![(either, xray), (xray, either)],
        required: vec![(xray, asia_v), (dysp, smoke)],
        ..HillClimbOptions::default()
    };
    // A start that contains a forbidden arc: it is dropped.
    let mut start = vec![Vec::new(); net.len()];
    start[xray].push(either);
    let r = hill_climb(&data, &start, &opts).expect("valid input");
    assert!(
        !has_arc(&r.parents, either, xray) && !has_arc(&r.parents, xray, either),
        "{:?}",
        r.parents
    );
    assert!(has_arc(&r.parents, xray, asia_v) && has_arc(&r.parents, dysp, smoke));
    // Without the ban the strongest dependence in ASIA is found.
    let free = hill_climb(&data, &start, &HillClimbOptions::default()).expect("valid input");
    assert!(has_arc(&free.parents, either, xray) || has_arc(&free.parents, xray, either));
    assert!(r.score < free.score);
    // Contradictory or impossible options are errors.
    let both = HillClimbOptions {
        forbidden: vec![(0, 1)],
        required: vec![(0, 1)],
        ..HillClimbOptions::default()
    };
    assert!(hill_climb(&data, &start, &both).is_err());
    let cycle = HillClimbOptions {
        required: vec![(0, 1), (1, 0)],
        ..HillClimbOptions::default()
    };
    assert!(matches!(
        hill_climb(&data, &start, &cycle),
        Err(BnError::Cycle(_))
    ));
    let bad = HillClimbOptions {
        epsilon: -1.0,
        ..HillClimbOptions::default()
    };
    assert!(hill_climb(&data, &start, &bad).is_err());
    let out_of_range = HillClimbOptions {
        required: vec![(0, 99)],
        ..HillClimbOptions::default()
    };
    assert!(hill_climb(&data, &start, &out_of_range).is_err());
}

#[test]
fn max_iterations_and_max_parents_limit_the_search() {
    let net = asia();
    let data = sample(&net, 3_000, &mut SmallRng::seed_from_u64(4));
    let start = vec![Vec::new(); net.len()];
    let one = HillClimbOptions {
        max_iterations: 2,
        ..HillClimbOptions::default()
    };
    let r = hill_climb(&data, &start, &one).expect("valid input");
    assert_eq!(r.moves.len(), 2);
    let capped = HillClimbOptions {
        max_parents: Some(1),
        ..HillClimbOptions::default()
    };
    let r = hill_climb(&data, &start, &capped).expect("valid input");
    assert!(r.parents.iter().all(|ps| ps.len() <= 1));
    assert!(r.moves.len() >= 4);
}

/// Timing on ALARM (run with `cargo test --release -p bnlearn -- --ignored --nocapture`).
#[test]
#[ignore = "timing report; run in release mode"]
fn alarm_timing() {
    let net = parse_bif(include_str!("../bif/alarm.bif"), "alarm.bif").expect("valid file");
    let data = sample(&net, 5_000, &mut SmallRng::seed_from_u64(1));
    let t0 = Instant::now();
    let start = crate::task::bn::mwst::chow_liu(&data, 0, false).expect("valid");
    let t1 = Instant::now();
    let r = hill_climb(&data, &start, &HillClimbOptions::default()).expect("valid");
    let t2 = Instant::now();
    let truth = bic(&data, net.parent_sets()).expect("a DAG");
    eprintln!(
        "ALARM 5000 rows: MWST {:.1} ms, hill climb {:.1} ms ({} iterations, {} moves), total {:.1} ms",
        (t1 - t0).as_secs_f64() * 1e3,
        (t2 - t1).as_secs_f64() * 1e3,
        r.iterations,
        r.moves.len(),
        (t2 - t0).as_secs_f64() * 1e3
    );
    eprintln!(
        "  MWST start BIC {:.3}, final BIC {:.3}, true DAG BIC {truth:.3}",
        r.start_score, r.score
    );
    eprintln!(
        "  SHD vs truth: DAG {}, CPDAG {}; arcs learned {}",
        shd_dag(net.parent_sets(), &r.parents).expect("DAGs"),
        shd_cpdag(net.parent_sets(), &r.parents).expect("DAGs"),
        r.parents.iter().map(Vec::len).sum::<usize>()
    );
    let t0 = Instant::now();
    let empty = hill_climb(
        &data,
        &vec![Vec::new(); net.len()],
        &HillClimbOptions::default(),
    )
    .expect("valid");
    eprintln!(
        "  empty start for comparison: {:.1} ms, {} moves, BIC {:.3}, CPDAG SHD {}",
        t0.elapsed().as_secs_f64() * 1e3,
        empty.moves.len(),
        empty.score,
        shd_cpdag(net.parent_sets(), &empty.parents).expect("DAGs")
    );
    let mut rng = SmallRng::seed_from_u64(1);
    let (small, data) = random_problem(10, 2_000, &mut rng);
    let t0 = Instant::now();
    let r = learn_dag(&data, 0, &HillClimbOptions::default()).expect("valid");
    eprintln!(
        "random 10 variables × 2000 rows: {:.2} ms, {} moves, CPDAG SHD {}",
        t0.elapsed().as_secs_f64() * 1e3,
        r.moves.len(),
        shd_cpdag(small.parent_sets(), &r.parents).expect("DAGs")
    );
}
