use crate::task::bn::{DiscreteData, Variable};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use super::*;

// ASIA's structure (Lauritzen & Spiegelhalter 1988) with strengthened CPTs and a noisy
// (not deterministic) "either", so that every Markov blanket is identifiable.
const ASIA: usize = 0;
const SMOKE: usize = 1;
const TUB: usize = 2;
const LUNG: usize = 3;
const BRONC: usize = 4;
const EITHER: usize = 5;
const XRAY: usize = 6;
const DYSP: usize = 7;
const NOISE: [usize; 3] = [8, 9, 10];

/// Forward-sample `n` rows: binary ASIA nodes plus three independent noise variables.
fn sample_asia(n: usize, seed: u64) -> DiscreteData {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut cols: Vec<Vec<u32>> = (0..11).map(|_| Vec::with_capacity(n)).collect();
    let mut bern = |p: f64| u32::from(rng.random::<f64>() < p);
    for _ in 0..n {
        let asia = bern(0.4);
        let smoke = bern(0.5);
        let tub = bern([0.1, 0.6][asia as usize]);
        let lung = bern([0.1, 0.6][smoke as usize]);
        let bronc = bern([0.2, 0.7][smoke as usize]);
        let either = bern([[0.05, 0.9], [0.9, 0.98]][tub as usize][lung as usize]);
        let xray = bern([0.1, 0.85][either as usize]);
        let dysp = bern([[0.1, 0.7], [0.65, 0.95]][either as usize][bronc as usize]);
        let n0 = bern(0.5);
        let n1 = bern(0.3) + bern(0.6);
        let n2 = bern(0.2);
        for (c, v) in cols.iter_mut().zip([
            asia, smoke, tub, lung, bronc, either, xray, dysp, n0, n1, n2,
        ]) {
            c.push(v);
        }
    }
    let names = [
        "asia", "smoke", "tub", "lung", "bronc", "either", "xray", "dysp", "n0", "n1", "n2",
    ];
    let vars = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let states: &[&str] = if i == NOISE[1] {
                &["0", "1", "2"]
            } else {
                &["0", "1"]
            };
            Variable::new(*name, states)
        })
        .collect();
    DiscreteData::new(vars, cols).unwrap()
}

fn sorted(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v
}

/// True Markov blankets (parents, children, spouses) of some nodes.
fn true_blankets() -> [(usize, Vec<usize>); 5] {
    [
        (EITHER, sorted(vec![TUB, LUNG, BRONC, XRAY, DYSP])), // spouse bronc via dysp
        (LUNG, sorted(vec![SMOKE, TUB, EITHER])),             // spouse tub via either
        (TUB, sorted(vec![ASIA, LUNG, EITHER])),              // spouse lung via either
        (DYSP, sorted(vec![BRONC, EITHER])),                  // no children
        (XRAY, vec![EITHER]),
    ]
}

#[test]
fn pc_and_mb_match_the_true_graph() {
    let data = sample_asia(10_000, 0);
    let p = HitonParams::default();
    assert_eq!(
        hiton_pc(&data, EITHER, &p).unwrap(),
        sorted(vec![TUB, LUNG, XRAY, DYSP])
    );
    for (t, mb) in true_blankets() {
        assert_eq!(hiton_mb(&data, t, &p).unwrap(), mb, "target {t}");
    }
    // Independent noise: empty blanket.
    for &nz in &NOISE {
        assert!(hiton_mb(&data, nz, &p).unwrap().is_empty(), "noise {nz}");
    }
}

#[test]
fn recovery_rate_over_datasets() {
    // At α = 0.05 a true independence is rejected 5 % of the time, so an occasional dataset
    // gives a wrong blanket; over ten datasets the exact blanket must dominate and noise
    // must (almost) never enter.
    let p = HitonParams::default();
    let mut exact = [0usize; 5];
    let mut noise_hits = 0;
    for seed in 1..=10 {
        let data = sample_asia(10_000, seed);
        for (i, (t, mb)) in true_blankets().into_iter().enumerate() {
            let got = hiton_mb(&data, t, &p).unwrap();
            exact[i] += usize::from(got == mb);
            noise_hits += got.iter().filter(|v| NOISE.contains(v)).count();
        }
    }
    // xray has six marginally associated non-blanket variables, each a chance for a false
    // dependence, so it is the least reliable target.
    assert!(
        exact.iter().all(|&e| e >= 7),
        "exact recoveries per target: {exact:?}"
    );
    assert!(
        exact.iter().sum::<usize>() >= 40,
        "exact recoveries per target: {exact:?}"
    );
    assert!(noise_hits <= 2, "noise entered {noise_hits} blankets");
}

#[test]
fn symmetry_correction_removes_collider_artefact() {
    // tub ⊥ dysp needs {either, lung|smoke|bronc}, but lung ∉ PC(tub) (marginally
    // independent of tub), so uncorrected HITON-PC keeps dysp; T ∉ PC(dysp) removes it.
    let data = sample_asia(10_000, 0);
    let raw = HitonParams {
        symmetry_correction: false,
        ..HitonParams::default()
    };
    assert!(hiton_pc(&data, TUB, &raw).unwrap().contains(&DYSP));
    assert_eq!(
        hiton_pc(&data, TUB, &HitonParams::default()).unwrap(),
        sorted(vec![ASIA, EITHER])
    );
}

#[test]
fn conditioning_limit_and_sample_heuristic_matter() {
    let data = sample_asia(10_000, 0);
    // With no conditioning allowed, PC(xray) is everything marginally associated with it.
    let p0 = HitonParams {
        max_conditioning: 0,
        symmetry_correction: false,
        ..HitonParams::default()
    };
    let marg = hiton_pc(&data, XRAY, &p0).unwrap();
    assert!(
        marg.contains(&TUB) && marg.contains(&LUNG) && marg.contains(&EITHER),
        "{marg:?}"
    );
    assert_eq!(
        hiton_pc(&data, XRAY, &HitonParams::default()).unwrap(),
        vec![EITHER]
    );
    // Demanding far more samples per df than exist skips every conditional test.
    let strict = HitonParams {
        min_samples_per_df: 1e9,
        ..p0
    };
    let p3 = HitonParams {
        max_conditioning: 3,
        ..strict
    };
    assert_eq!(hiton_pc(&data, XRAY, &p3).unwrap(), marg);
}

#[test]
fn invalid_arguments_are_errors() {
    let data = sample_asia(50, 4);
    assert!(hiton_pc(&data, 11, &HitonParams::default()).is_err());
    let bad = HitonParams {
        alpha: 1.5,
        ..HitonParams::default()
    };
    assert!(hiton_mb(&data, 0, &bad).is_err());
}

#[test]
fn combinations_enumerate_all_subsets() {
    let mut c = Combinations::new(5, 3);
    let mut all = Vec::new();
    while let Some(s) = c.next_indices() {
        all.push(s.to_vec());
    }
    assert_eq!(all.len(), 10);
    assert_eq!(all[0], vec![0, 1, 2]);
    assert_eq!(all[9], vec![2, 3, 4]);
    let mut e = Combinations::new(2, 0);
    assert_eq!(e.next_indices(), Some(&[][..]));
    assert_eq!(e.next_indices(), None);
    assert_eq!(Combinations::new(2, 3).next_indices(), None);
}
