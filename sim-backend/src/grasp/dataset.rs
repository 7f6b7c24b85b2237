//! Dataset generation (paper D, Sec. IV-A, Fig. 1): for each object, its share of the
//! hypotheses ([`allocation`]); each is planned in simulation (re-drawn up to
//! `SamplerParams::attempts` times, and failed, when fewer than two fingers read contact on
//! their pads), labelled by the tutor's
//! geometric constraints, executed with pose noise, assessed for the three manipulations,
//! and described by Table I's features.
//!
//! Hypothesis `i` of object `k` draws everything from its own RNG, seeded from
//! (`seed`, `k`, `i`), so the dataset does not depend on the number of threads.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

use super::execute::{PoseNoise, execute, object_to_world, plan};
use super::features::{GraspFeatures, features};
use super::labels::{LabelParams, Task, geometric};
use super::objects::GraspObject;
use super::sampler::{SamplerParams, sample};
use super::stability::{Manipulation, StabilityParams, assess, contacts};
use crate::touch::objects::{ObjectPose, TouchObject};
use crate::touch::touch_sim::{ShiftNoise, TactileHand, TouchOutcome};

/// One grasp of the dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspRecord {
    /// Object name.
    pub object: String,
    /// Hypothesis index within its object (its RNG stream).
    pub hypothesis: u64,
    /// Table I features.
    pub features: GraspFeatures,
    /// T_sim: the geometric constraint per task (planned grasp).
    pub geometric: [bool; 3],
    /// Stability of Tr, R90, R180 in the noisy execution.
    pub stable: [bool; 3],
    /// Stability margins of Tr, R90, R180 (≥ 0 stable; see `stability`).
    pub margin: [f64; 3],
    /// Final label T per task = geometric ∧ stable.
    pub label: [bool; 3],
}

impl GraspRecord {
    /// The final label of `task`.
    pub fn positive(&self, task: Task) -> bool {
        self.label[task.index()]
    }
}

/// Generation settings.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetParams {
    /// Hypotheses per object on average: `hypotheses_per_object × objects` are drawn in all
    /// and shared out by `class_weights`.
    pub hypotheses_per_object: usize,
    /// Relative share of the hypotheses per object of each class, indexed by `obcl`
    /// (bottle, mug). Mugs weigh more by default (1 : 3, so a mug gets 3 times the
    /// hypotheses of a bottle): they are the only dish-washing positives (paper D, Sec.
    /// IV-A: "only the mugs afford dishwashing"), and their rim, hole and handle make a
    /// smaller share of their grasps good for pouring and dish-washing than a bottle's.
    pub class_weights: [f64; 2],
    /// Base seed.
    pub seed: u64,
    /// Worker threads (0: all available cores).
    pub threads: usize,
    /// Hypothesis sampler.
    pub sampler: SamplerParams,
    /// Execution noise.
    pub noise: PoseNoise,
    /// Stability model.
    pub stability: StabilityParams,
    /// Task constraints.
    pub labels: LabelParams,
    /// The tactile hand (its `shift` is ignored: grasped objects are fixed).
    pub hand: TactileHand,
    /// Where each object stands (the features are object-frame, so this changes nothing
    /// but the world coordinates of the simulation).
    pub placement: ObjectPose,
}

impl Default for DatasetParams {
    fn default() -> Self {
        Self {
            hypotheses_per_object: 100,
            class_weights: [1.0, 3.0],
            seed: 1,
            threads: 0,
            sampler: SamplerParams::default(),
            noise: PoseNoise::default(),
            stability: StabilityParams::default(),
            labels: LabelParams::default(),
            hand: TactileHand {
                shift: ShiftNoise::NONE,
                ..TactileHand::default()
            },
            placement: ObjectPose::IDENTITY,
        }
    }
}

/// Generation progress, reported after each hypothesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Hypotheses processed.
    pub done: usize,
    /// Hypotheses in all.
    pub total: usize,
}

/// A generated dataset.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraspDataset {
    /// Successful grasps, by object then hypothesis index.
    pub records: Vec<GraspRecord>,
    /// Per object: (name, hypotheses none of whose draws had tactile contact on 2 fingers or more).
    pub failed: Vec<(String, usize)>,
}

/// The RNG of hypothesis `i` of object `k` (SplitMix64-style mixing of the three).
pub fn hypothesis_rng(seed: u64, k: usize, i: usize) -> SmallRng {
    let mut z = seed
        ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    SmallRng::seed_from_u64(z ^ (z >> 31))
}

/// Run hypothesis `i` on `object` (already placed as `placed`): `None` for a failed grasp.
pub fn run_hypothesis(
    object: &GraspObject,
    placed: &TouchObject,
    params: &DatasetParams,
    rng: &mut SmallRng,
    index: u64,
) -> Option<GraspRecord> {
    let hand = &params.hand;
    let model = &hand.model;
    // A finger holds the object when its pads read contact (a link touching with its back
    // or side does not count); the planner re-draws grasps held by fewer than two.
    let holds = |o: &TouchOutcome| {
        let mut holding = [false; 3];
        for c in &o.cells {
            holding[c.finger] = true;
        }
        holding.iter().filter(|&&t| t).count() >= 2
    };
    let planned = (0..params.sampler.attempts.max(1)).find_map(|_| {
        let h = sample(object, &params.sampler, rng);
        let planned = plan(hand, object, placed, &h, rng);
        holds(&planned).then_some(planned)
    })?;
    let to_object = object_to_world(placed).inverse();
    let planned_hand = to_object * planned.hand_pose;
    let geom = geometric(
        object,
        model,
        &planned_hand,
        planned.finger_angles,
        &params.labels,
    );
    let executed = execute(hand, placed, &planned.hand_pose, &params.noise, rng);
    let executed_hand = to_object * executed.hand_pose;
    let cs = contacts(&executed, model, &to_object);
    let mut margin = [0.0; 3];
    for (m, out) in Manipulation::ALL.iter().zip(&mut margin) {
        *out = assess(object, &cs, &executed_hand, *m, &params.stability).margin;
    }
    let stable = margin.map(|m| m >= 0.0);
    Some(GraspRecord {
        object: object.name().to_owned(),
        hypothesis: index,
        features: features(object, model, &planned_hand, &executed),
        geometric: geom,
        stable,
        margin,
        label: [0, 1, 2].map(|t| geom[t] && stable[t]),
    })
}

/// How many hypotheses each object gets: `hypotheses_per_object × objects.len()` shared in
/// proportion to the class weights (largest remainders round up, ties to the earlier
/// object), so the split depends on nothing but the objects and the parameters. Weights that
/// are all zero, negative or not finite fall back to an equal split.
pub fn allocation(objects: &[GraspObject], params: &DatasetParams) -> Vec<usize> {
    let total = params.hypotheses_per_object * objects.len();
    let weight = |o: &GraspObject| {
        let w = params.class_weights[o.class().code() as usize];
        if w.is_finite() && w > 0.0 { w } else { 0.0 }
    };
    let mut w: Vec<f64> = objects.iter().map(weight).collect();
    let mut sum: f64 = w.iter().sum();
    if sum <= 0.0 {
        w = vec![1.0; objects.len()];
        sum = objects.len() as f64;
    }
    let exact: Vec<f64> = w.iter().map(|w| w / sum * total as f64).collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| e.floor() as usize).collect();
    let short = total.saturating_sub(counts.iter().sum());
    let mut order: Vec<usize> = (0..objects.len()).collect();
    order.sort_by(|&a, &b| {
        let (ra, rb) = (exact[a] - exact[a].floor(), exact[b] - exact[b].floor());
        rb.total_cmp(&ra).then(a.cmp(&b))
    });
    for &k in order.iter().take(short) {
        counts[k] += 1;
    }
    counts
}

/// Generate the dataset for `objects`, in parallel; `progress` is called after every
/// hypothesis (from the worker threads).
pub fn generate(
    objects: &[GraspObject],
    params: &DatasetParams,
    progress: Option<&(dyn Fn(Progress) + Sync)>,
) -> GraspDataset {
    let counts = allocation(objects, params);
    // First job of each object: job j is hypothesis j − start[k] of object k.
    let start: Vec<usize> = counts
        .iter()
        .scan(0, |acc, c| {
            let s = *acc;
            *acc += c;
            Some(s)
        })
        .collect();
    let total: usize = counts.iter().sum();
    let threads = if params.threads == 0 {
        std::thread::available_parallelism().map_or(1, |t| t.get())
    } else {
        params.threads
    }
    .clamp(1, total.max(1));
    let placed: Vec<TouchObject> = objects
        .iter()
        .map(|o| TouchObject::new(o.shape().clone(), params.placement))
        .collect();
    let results: Vec<Mutex<Option<GraspRecord>>> = (0..total).map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let j = next.fetch_add(1, Ordering::Relaxed);
                    if j >= total {
                        break;
                    }
                    let k = start.partition_point(|&s| s <= j) - 1;
                    let i = j - start[k];
                    let mut rng = hypothesis_rng(params.seed, k, i);
                    let r = run_hypothesis(&objects[k], &placed[k], params, &mut rng, i as u64);
                    if let Ok(mut slot) = results[j].lock() {
                        *slot = r;
                    }
                    let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                    if let Some(cb) = progress {
                        cb(Progress { done: d, total });
                    }
                }
            });
        }
    });
    let mut out = GraspDataset::default();
    let mut slots = results.into_iter().map(|m| m.into_inner().ok().flatten());
    for (o, &n) in objects.iter().zip(&counts) {
        let mut failed = 0;
        for _ in 0..n {
            match slots.next().flatten() {
                Some(r) => out.records.push(r),
                None => failed += 1,
            }
        }
        out.failed.push((o.name().to_owned(), failed));
    }
    out
}

impl GraspDataset {
    /// Positives and negatives of `task`.
    pub fn counts(&self, task: Task) -> (usize, usize) {
        let p = self.records.iter().filter(|r| r.positive(task)).count();
        (p, self.records.len() - p)
    }

    /// A balanced subset for `task` (paper D: "equal number of positive and negative
    /// samples"): indices of `min(positives, negatives, max_per_class)` random positives and
    /// as many random negatives, in ascending order.
    pub fn balanced<R: Rng + ?Sized>(
        &self,
        task: Task,
        max_per_class: usize,
        rng: &mut R,
    ) -> Vec<usize> {
        let (mut pos, mut neg): (Vec<usize>, Vec<usize>) =
            (0..self.records.len()).partition(|&i| self.records[i].positive(task));
        pos.shuffle(rng);
        neg.shuffle(rng);
        let k = pos.len().min(neg.len()).min(max_per_class);
        let mut out: Vec<usize> = pos[..k].iter().chain(&neg[..k]).copied().collect();
        out.sort_unstable();
        out
    }
}
