//! `glance experiment touch`: paper A, Section IV on the simulated objects. Every object is
//! explored by ordered touches (maximum variance) and by random touches (several runs)
//! until every action of the grid has been tried; descriptors are compared with the
//! all-touch result (Fig. 3), embedded spectrally (Fig. 4), shown as similarity matrices
//! (Fig. 5) and summarised by the within/between-category distance quotient (Fig. 7).
//! Beyond the paper: Chamfer distance and voxel IoU to the true shape.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Context;
use glam::{DVec3, Vec3};
use glance::touch::descriptor::{PAPER_MMD_SIGMA, similarity_matrix};
use glance::touch::exploration::{Exploration, ExplorationParams};
use glance::touch::hand::HandModel;
use glance::touch::marching::ScalarGrid;
use glance::touch::metrics::{ChamferTarget, sample_surface_above_table, voxel_iou};
use glance::touch::mmd::{mmd_squared_with, within_sum};
use glance::touch::planner::Strategy;
use glance::touch::references::ReferenceLibrary;
use glance::touch::spectral::{
    adjusted_rand_index, kmeans, spectral_embedding, within_between_quotient,
};
use glance_sim::touch::objects::{Category, PAPER_OBJECTS, TouchObjectShape, paper_object};
use glance_sim::touch::world::{SceneLayout, TouchWorld};
use rand::seq::SliceRandom;
use rand::{SeedableRng, rngs::SmallRng};

use super::experiment_touch_plots as plots;

/// Touch counts at which random runs are described (ordered runs: every touch).
pub const CHECKPOINTS: [usize; 19] = [
    0, 1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25, 30, 35, 40, 45, 50, 54,
];
/// Touch counts of the spectral embeddings (paper A, Fig. 4).
pub const EMBEDDING_TOUCHES: [usize; 5] = [0, 1, 4, 12, 54];

/// `glance experiment touch`.
#[derive(clap::Args, Debug)]
pub struct ExperimentTouchArgs {
    /// Output folder.
    #[arg(long, default_value = "experiment-touch")]
    pub out: PathBuf,
    /// Random runs per object (paper A: 10).
    #[arg(long, default_value_t = 10)]
    pub random_runs: usize,
    /// Stop each run after this many touches (the grid has 54).
    #[arg(long, default_value_t = 54)]
    pub max_touches: usize,
    /// Seed of the simulator and of the random orders.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// The model at one touch count.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// Touches integrated.
    pub touches: usize,
    /// Curvature sample, 1/cm.
    pub curvatures: Vec<[f64; 2]>,
    /// The curvature sample's own kernel sum for the two-sample test (computed once, used
    /// in every comparison).
    pub curvature_within: f64,
    /// Zernike norms.
    pub zernike: Vec<f64>,
    /// Chamfer distance to the true surface above the table, mm.
    pub chamfer_mm: f64,
    /// Voxel IoU with the true shape.
    pub iou: f64,
    /// Largest posterior variance on the surface (ordered runs only; NaN otherwise).
    pub max_variance: f64,
}

/// One exploration run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Object index in [`PAPER_OBJECTS`].
    pub object: usize,
    /// Ordered or random.
    pub strategy: Strategy,
    /// Run number (0 for ordered).
    pub run: usize,
    /// Checkpoints in touch order; the last is the all-touch model.
    pub checkpoints: Vec<Checkpoint>,
    /// Seconds the run took.
    pub seconds: f64,
}

impl Run {
    /// The checkpoint with the most touches ≤ `t`.
    pub fn at(&self, t: usize) -> &Checkpoint {
        self.checkpoints
            .iter()
            .rev()
            .find(|c| c.touches <= t)
            .unwrap_or(&self.checkpoints[0])
    }

    /// The all-touch model.
    pub fn last(&self) -> &Checkpoint {
        self.checkpoints.last().unwrap_or(&self.checkpoints[0])
    }
}

fn category_index(c: Option<Category>) -> usize {
    match c {
        Some(Category::Cylinder) => 0,
        Some(Category::Box) => 1,
        _ => 2,
    }
}

/// Category names in [`category_index`] order.
pub const CATEGORIES: [&str; 3] = ["cylinder", "box", "spray"];

/// Ground truth of a run, in the first view's frame (where the object stood at the start):
/// surface samples and the occupancy of the model's voxel grid (fixed for a run) above the
/// table.
struct Truth {
    surface: ChamferTarget,
    /// Grid nodes above the table.
    above: Vec<usize>,
    /// Whether each of them is inside the object.
    inside: Vec<bool>,
}

impl Truth {
    fn new(world0: &TouchWorld, grid: &ScalarGrid) -> Self {
        let m = world0.object.world_mesh();
        let v: Vec<DVec3> = m.positions.iter().map(|p| Vec3::as_dvec3(*p)).collect();
        let [nx, ny, _] = grid.dims;
        let above: Vec<usize> = (0..grid.values.len())
            .filter(|&idx| grid.origin.z + grid.spacing * (idx / (nx * ny)) as f64 >= 0.0)
            .collect();
        let (lo, hi) = world0.object.world_bounds();
        let inside = above
            .iter()
            .map(|&idx| {
                let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
                let p = (grid.origin + grid.spacing * DVec3::new(i as f64, j as f64, k as f64))
                    .as_vec3();
                p.cmpge(lo).all() && p.cmple(hi).all() && world0.object.contains(p)
            })
            .collect();
        Self {
            surface: ChamferTarget::new(sample_surface_above_table(&v, &m.triangles, 0.003)),
            above,
            inside,
        }
    }
}

/// The descriptors at `touches`; the accuracy only if `full` (at [`CHECKPOINTS`] and the
/// last touch: it costs more than the descriptors), NaN otherwise.
fn checkpoint(ex: &Exploration, touches: usize, truth: &Truth, full: bool) -> Checkpoint {
    let state = ex.state().expect("updated before every checkpoint");
    let d = &state.descriptor;
    if !full {
        return Checkpoint {
            touches,
            curvatures: d.curvatures.clone(),
            curvature_within: within_sum(&d.curvatures, PAPER_MMD_SIGMA),
            zernike: d.zernike.norms.clone(),
            chamfer_mm: f64::NAN,
            iou: f64::NAN,
            max_variance: state.max_variance,
        };
    }
    let model = sample_surface_above_table(&d.mesh.vertices, &d.mesh.triangles, 0.003);
    let occupied: Vec<bool> = truth
        .above
        .iter()
        .map(|&i| state.grid.values[i] <= 0.0)
        .collect();
    Checkpoint {
        touches,
        curvatures: d.curvatures.clone(),
        curvature_within: within_sum(&d.curvatures, PAPER_MMD_SIGMA),
        zernike: d.zernike.norms.clone(),
        chamfer_mm: truth.surface.distance(&model) * 1e3,
        iou: voxel_iou(&occupied, &truth.inside),
        max_variance: state.max_variance,
    }
}

/// Explores one object with one strategy.
pub fn run_one(
    object: usize,
    strategy: Strategy,
    run: usize,
    seed: u64,
    max_touches: usize,
) -> anyhow::Result<Run> {
    let name = PAPER_OBJECTS[object];
    let shape: TouchObjectShape = paper_object(name).context("paper object")?;
    let run_seed = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((object as u64) << 32 | run as u64 | ((strategy as u64) << 20));
    let mut world = TouchWorld::new(shape, SceneLayout::default(), run_seed);
    let world0 = TouchWorld::new(world.object.shape.clone(), SceneLayout::default(), 0);
    let start = std::time::Instant::now();
    let cloud = world.view();
    let mut ex = Exploration::start(
        &cloud,
        world.eye(),
        HandModel::sdh(),
        ExplorationParams::default(),
    )
    .with_context(|| format!("{name}: first model"))?;
    let mut rng = SmallRng::seed_from_u64(run_seed ^ 0x5151);
    ex.update()
        .with_context(|| format!("{name}: first update"))?;
    let truth = Truth::new(&world0, &ex.state().context("first update")?.grid);
    let mut checkpoints = vec![checkpoint(&ex, 0, &truth, true)];
    let mut stage = [0.0f64; 3]; // touch + view + ICP, update, checkpoint
    // Random: a random order of the actions valid on the first model.
    let mut order: Vec<usize> = ex
        .state()
        .map(|s| {
            s.predictions
                .iter()
                .filter(|p| p.valid)
                .map(|p| p.index)
                .collect()
        })
        .unwrap_or_default();
    order.shuffle(&mut rng);
    let mut t = 0usize;
    while t < max_touches {
        let next = match strategy {
            Strategy::Random => order.get(t).and_then(|&i| ex.touch_at(i)),
            other => ex.next_touch(other, &mut rng),
        };
        let Some(next) = next else { break };
        let clock = std::time::Instant::now();
        let outcome = world.touch(next.action, next.axis);
        t += 1;
        let view = world.view();
        if let Err(e) = ex.register_view(&view, t as u32) {
            tracing::warn!("{name} touch {t}: {e}");
        }
        let contacts: Vec<DVec3> = outcome
            .cells
            .iter()
            .map(|c| c.position.as_dvec3())
            .collect();
        ex.add_touch(Some(next.index), &contacts)?;
        let touch_s = clock.elapsed().as_secs_f64();
        stage[0] += touch_s;
        let last = t == max_touches || t == order.len();
        match strategy {
            Strategy::Random if !(CHECKPOINTS.contains(&t) || last) => continue,
            Strategy::Random => ex.update_descriptors(),
            _ => ex.update(),
        }
        .with_context(|| format!("{name}: update after touch {t}"))?;
        let t1 = clock.elapsed().as_secs_f64();
        checkpoints.push(checkpoint(&ex, t, &truth, CHECKPOINTS.contains(&t) || last));
        let t2 = clock.elapsed().as_secs_f64();
        stage[1] += t1 - touch_s;
        stage[2] += t2 - t1;
    }
    // The all-touch model always gets its accuracy (the run may end between checkpoints).
    if let Some(c) = checkpoints.last_mut()
        && c.chamfer_mm.is_nan()
    {
        *c = checkpoint(&ex, c.touches, &truth, true);
    }
    tracing::info!(
        "{name} {strategy:?}: touch/ICP {:.1} s, updates {:.1} s, checkpoints {:.1} s",
        stage[0],
        stage[1],
        stage[2]
    );
    Ok(Run {
        object,
        strategy,
        run,
        checkpoints,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// √MMD² between two curvature samples (the explorations' default kernel width).
fn curvature_distance(a: &Checkpoint, b: &Checkpoint) -> f64 {
    mmd_squared_with(
        &a.curvatures,
        a.curvature_within,
        &b.curvatures,
        b.curvature_within,
        PAPER_MMD_SIGMA,
    )
    .max(0.0)
    .sqrt()
}

fn zernike_distance(a: &Checkpoint, b: &Checkpoint) -> f64 {
    a.zernike
        .iter()
        .zip(&b.zernike)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Distance matrix over objects at `t` touches, for one run per object (symmetric, zero
/// diagonal).
fn distances(runs: &[&Run], t: usize, zernike: bool) -> Vec<Vec<f64>> {
    let n = runs.len();
    let mut d = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in i + 1..n {
            let (ca, cb) = (runs[i].at(t), runs[j].at(t));
            let v = if zernike {
                zernike_distance(ca, cb)
            } else {
                curvature_distance(ca, cb)
            };
            d[i][j] = v;
            d[j][i] = v;
        }
    }
    d
}

/// A dense square matrix, row-major.
type Matrix = Vec<Vec<f64>>;

/// Distance matrices of several run sets at several touch counts, computed once, in
/// parallel (each curvature distance is a 500 × 500 two-sample test).
struct DistanceCache {
    ts: Vec<usize>,
    /// [set][t index].
    mats: Vec<Vec<Vec<Vec<f64>>>>,
}

impl DistanceCache {
    fn new(sets: &[Vec<&Run>], ts: &[usize], zernike: bool, threads: usize) -> Self {
        let jobs: Vec<(usize, usize)> = (0..sets.len())
            .flat_map(|s| (0..ts.len()).map(move |k| (s, k)))
            .collect();
        let next = AtomicUsize::new(0);
        let out: Mutex<Vec<((usize, usize), Matrix)>> = Mutex::new(Vec::new());
        std::thread::scope(|sc| {
            for _ in 0..threads {
                sc.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&(s, k)) = jobs.get(i) else { break };
                        let d = distances(&sets[s], ts[k], zernike);
                        if let Ok(mut v) = out.lock() {
                            v.push(((s, k), d));
                        }
                    }
                });
            }
        });
        let mut mats = vec![vec![Vec::new(); ts.len()]; sets.len()];
        for ((s, k), d) in out.into_inner().unwrap_or_default() {
            mats[s][k] = d;
        }
        Self {
            ts: ts.to_vec(),
            mats,
        }
    }

    /// The matrix of set `s` at the largest cached touch count ≤ `t`.
    fn get(&self, s: usize, t: usize) -> &[Vec<f64>] {
        let k = self.ts.iter().rposition(|&x| x <= t).unwrap_or(0);
        &self.mats[s][k]
    }
}

/// A 2-D embedding and whether k-means (k = 3) on it recovers the categories (adjusted
/// Rand index).
pub struct Embedding {
    /// 2-D spectral coordinates per object.
    pub points: Vec<[f64; 2]>,
    /// ARI of k-means against the categories.
    pub ari: f64,
}

fn embed(d: &[Vec<f64>], classes: &[usize], seed: u64) -> Embedding {
    let s = similarity_matrix(d);
    let points = spectral_embedding(&s, 2)
        .map(|e| e.iter().map(|r| [r[0], r[1]]).collect())
        .unwrap_or_else(|_| vec![[f64::NAN; 2]; d.len()]);
    // k-means on the 2-D embedding itself, as paper A does ("the three classes can still
    // be trivially found using e.g. k-means clustering" on Fig. 4).
    let rows: Vec<Vec<f64>> = points.iter().map(|p| p.to_vec()).collect();
    let ari =
        kmeans(&rows, 3, 20, seed).map_or(f64::NAN, |k| adjusted_rand_index(&k.labels, classes));
    Embedding { points, ari }
}

/// First touch count of `ts` from which `ok` holds at every later count; `None` if never.
fn settles(ts: &[usize], ok: impl Fn(usize) -> bool) -> Option<usize> {
    let mut first = None;
    for &t in ts {
        if ok(t) {
            first.get_or_insert(t);
        } else {
            first = None;
        }
    }
    first
}

/// Runs the experiment.
pub fn run(args: &ExperimentTouchArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let n_obj = PAPER_OBJECTS.len();
    let mut jobs: Vec<(usize, Strategy, usize)> =
        (0..n_obj).map(|o| (o, Strategy::Ordered, 0)).collect();
    for r in 0..args.random_runs {
        jobs.extend((0..n_obj).map(|o| (o, Strategy::Random, r)));
    }
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<anyhow::Result<Run>>> = Mutex::new(Vec::new());
    let started = std::time::Instant::now();
    eprintln!("{} runs on {threads} threads", jobs.len());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&(o, strategy, r)) = jobs.get(i) else { break };
                    let result = run_one(o, strategy, r, args.seed, args.max_touches);
                    let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                    if let Ok(run) = &result {
                        eprintln!(
                            "[{k}/{}] {} {:?} #{r}: {} touches, Chamfer {:.1} → {:.1} mm, {:.0} s ({:.0} s elapsed)",
                            jobs.len(),
                            PAPER_OBJECTS[o],
                            strategy,
                            run.last().touches,
                            run.checkpoints[0].chamfer_mm,
                            run.last().chamfer_mm,
                            run.seconds,
                            started.elapsed().as_secs_f64()
                        );
                    }
                    if let Ok(mut v) = results.lock() {
                        v.push(result);
                    }
                }
            });
        }
    });
    let mut runs: Vec<Run> = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a worker panicked"))?
        .into_iter()
        .collect::<anyhow::Result<_>>()?;
    runs.sort_by_key(|r| (r.strategy as u8, r.run, r.object));
    let total_s = started.elapsed().as_secs_f64();
    analyse(args, &runs, total_s, threads)
}

fn analyse(
    args: &ExperimentTouchArgs,
    runs: &[Run],
    total_s: f64,
    threads: usize,
) -> anyhow::Result<()> {
    let n_obj = PAPER_OBJECTS.len();
    let classes: Vec<usize> = PAPER_OBJECTS
        .iter()
        .map(|n| category_index(paper_object(n).and_then(|s| s.category())))
        .collect();
    let ordered: Vec<&Run> = (0..n_obj)
        .filter_map(|o| {
            runs.iter()
                .find(|r| r.object == o && r.strategy == Strategy::Ordered)
        })
        .collect();
    let random: Vec<Vec<&Run>> = (0..args.random_runs)
        .map(|k| {
            (0..n_obj)
                .filter_map(|o| {
                    runs.iter()
                        .find(|r| r.object == o && r.strategy == Strategy::Random && r.run == k)
                })
                .collect()
        })
        .filter(|v: &Vec<&Run>| v.len() == n_obj)
        .collect();
    anyhow::ensure!(ordered.len() == n_obj, "missing ordered runs");
    let ts: Vec<usize> = CHECKPOINTS
        .iter()
        .copied()
        .filter(|&t| t <= args.max_touches)
        .collect();
    let mut cache_ts = ts.clone();
    cache_ts.extend(EMBEDDING_TOUCHES.iter().filter(|t| !ts.contains(t)));
    cache_ts.sort_unstable();
    eprintln!("comparing descriptors…");
    let mut sets: Vec<Vec<&Run>> = vec![ordered.clone()];
    sets.extend(random.iter().cloned());
    let curv = DistanceCache::new(&sets, &cache_ts, false, threads);
    let zern = DistanceCache::new(&sets[..1], &cache_ts, true, threads);

    // Fig. 3: distance of each checkpoint's curvatures to the all-touch (ordered) result.
    let mut conv = String::from(
        "object,strategy,run,touches,curvature_distance,zernike_distance,chamfer_mm,iou,max_variance\n",
    );
    for r in runs {
        let reference = ordered[r.object].last();
        for c in &r.checkpoints {
            let _ = writeln!(
                conv,
                "{},{:?},{},{},{:.6},{:.6},{:.3},{:.4},{:.4}",
                PAPER_OBJECTS[r.object],
                r.strategy,
                r.run,
                c.touches,
                curvature_distance(c, reference),
                zernike_distance(c, reference),
                c.chamfer_mm,
                c.iou,
                c.max_variance
            );
        }
    }
    std::fs::write(args.out.join("convergence.csv"), conv)?;
    plots::convergence(
        &args.out.join("convergence.png"),
        runs,
        &ordered,
        &ts,
        curvature_distance,
    )?;

    // Fig. 4: embeddings; k-means recovery.
    let mut emb_csv = String::from("descriptor,strategy,touches,object,x,y,ari\n");
    let mut rows: Vec<(String, Vec<Embedding>)> = Vec::new();
    let mut ari_curves: Vec<(String, Vec<(usize, f64)>)> = Vec::new();
    let n_random = random.len();
    for (label, cache, set_ids) in [
        ("curvature, ordered", &curv, vec![0usize]),
        (
            "curvature, random",
            &curv,
            (1..=n_random).collect::<Vec<_>>(),
        ),
        ("Zernike, ordered", &zern, vec![0usize]),
    ] {
        let mut fig_row = Vec::new();
        for &t in &EMBEDDING_TOUCHES {
            if let Some(&first) = set_ids.first() {
                let e = embed(cache.get(first, t), &classes, args.seed);
                for (o, p) in e.points.iter().enumerate() {
                    let _ = writeln!(
                        emb_csv,
                        "{},{t},{},{:.5},{:.5},{:.3}",
                        label.replace(", ", ","),
                        PAPER_OBJECTS[o],
                        p[0],
                        p[1],
                        e.ari
                    );
                }
                fig_row.push(e);
            }
        }
        rows.push((label.to_string(), fig_row));
        // ARI against touches, per run.
        for (k, &set) in set_ids.iter().enumerate() {
            let curve: Vec<(usize, f64)> = ts
                .iter()
                .map(|&t| (t, embed(cache.get(set, t), &classes, args.seed).ari))
                .collect();
            ari_curves.push((format!("{label} #{k}"), curve));
        }
    }
    std::fs::write(args.out.join("embeddings.csv"), emb_csv)?;
    let mut ari_csv = String::from("descriptor,strategy,run,touches,ari\n");
    for (label, curve) in &ari_curves {
        let (what, run) = label.rsplit_once(" #").unwrap_or((label, "0"));
        for (t, a) in curve {
            let _ = writeln!(ari_csv, "{},{run},{t},{a:.4}", what.replace(", ", ","));
        }
    }
    std::fs::write(args.out.join("ari.csv"), ari_csv)?;
    plots::embeddings(&args.out.join("embeddings.png"), &rows, &classes)?;

    // Fig. 5: similarity matrices of the all-touch models.
    let final_t = args.max_touches;
    let sim_c = similarity_matrix(curv.get(0, final_t));
    let sim_z = similarity_matrix(zern.get(0, final_t));
    let mut sim_csv = String::from("descriptor,object");
    for n in PAPER_OBJECTS {
        let _ = write!(sim_csv, ",{n}");
    }
    sim_csv.push('\n');
    for (label, m) in [("curvature", &sim_c), ("zernike", &sim_z)] {
        for (i, row) in m.iter().enumerate() {
            let _ = write!(sim_csv, "{label},{}", PAPER_OBJECTS[i]);
            for v in row {
                let _ = write!(sim_csv, ",{v:.4}");
            }
            sim_csv.push('\n');
        }
    }
    std::fs::write(args.out.join("similarity.csv"), sim_csv)?;
    plots::similarity(&args.out.join("similarity.png"), &sim_c, &sim_z)?;

    // Fig. 7: within/between quotient against touches.
    // Set 0 of the cache is the ordered runs, set k + 1 random run k.
    let quotient = |set: usize, t: usize| within_between_quotient(curv.get(set, t), &classes);
    let q_ordered: Vec<(usize, f64)> = ts.iter().map(|&t| (t, quotient(0, t))).collect();
    let q_random: Vec<(usize, f64)> = ts
        .iter()
        .map(|&t| {
            let v: Vec<f64> = (1..=random.len()).map(|s| quotient(s, t)).collect();
            (t, v.iter().sum::<f64>() / v.len().max(1) as f64)
        })
        .collect();
    let mut q_csv = String::from("touches,ordered,random_mean\n");
    for ((t, a), (_, b)) in q_ordered.iter().zip(&q_random) {
        let _ = writeln!(q_csv, "{t},{a:.4},{b:.4}");
    }
    std::fs::write(args.out.join("quotient.csv"), q_csv)?;
    plots::quotient(&args.out.join("quotient.png"), &q_ordered, &q_random)?;

    // Beyond the paper: accuracy against touches.
    let mean_at = |set: &[&Run], t: usize, f: fn(&Checkpoint) -> f64| {
        set.iter().map(|r| f(r.at(t))).sum::<f64>() / set.len().max(1) as f64
    };
    let all_random: Vec<&Run> = random.iter().flatten().copied().collect();
    let acc: Vec<(usize, [f64; 4])> = ts
        .iter()
        .map(|&t| {
            (
                t,
                [
                    mean_at(&ordered, t, |c| c.chamfer_mm),
                    mean_at(&all_random, t, |c| c.chamfer_mm),
                    mean_at(&ordered, t, |c| c.iou),
                    mean_at(&all_random, t, |c| c.iou),
                ],
            )
        })
        .collect();
    let mut acc_csv =
        String::from("touches,chamfer_mm_ordered,chamfer_mm_random,iou_ordered,iou_random\n");
    for (t, v) in &acc {
        let _ = writeln!(
            acc_csv,
            "{t},{:.3},{:.3},{:.4},{:.4}",
            v[0], v[1], v[2], v[3]
        );
    }
    std::fs::write(args.out.join("accuracy.csv"), acc_csv)?;
    plots::accuracy(&args.out.join("accuracy.png"), &acc)?;

    // Reference library from the all-touch models (for glance-touchd's category scores).
    let lib = ReferenceLibrary {
        categories: CATEGORIES.iter().map(|s| s.to_string()).collect(),
        shapes: ordered
            .iter()
            .map(|r| glance::touch::references::ReferenceShape {
                name: PAPER_OBJECTS[r.object].into(),
                category: CATEGORIES[classes[r.object]].into(),
                curvatures: r.last().curvatures.clone(),
                zernike: r.last().zernike.clone(),
            })
            .collect(),
        mmd_sigma: PAPER_MMD_SIGMA,
        scale: {
            let d = curv.get(0, final_t);
            let mut off: Vec<f64> = (0..n_obj)
                .flat_map(|i| (i + 1..n_obj).map(move |j| (i, j)))
                .map(|(i, j)| d[i][j])
                .collect();
            off.sort_by(f64::total_cmp);
            off.get(off.len() / 2).copied().unwrap_or(1.0).max(1e-12)
        },
    };
    lib.save(&args.out.join("references.json"))?;

    // The table.
    let recovered = |curve: &[(usize, f64)]| {
        settles(&ts, |t| curve.iter().any(|&(tt, a)| tt == t && a >= 0.999))
    };
    let fmt = |t: Option<usize>| t.map_or("never".to_string(), |t| t.to_string());
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Touch planning — paper A, Section IV, on the simulated objects\n"
    );
    let _ = writeln!(
        md,
        "{} objects, ordered touches and {} random runs each, up to {} touches; {:.0} s in all.\n",
        n_obj, args.random_runs, args.max_touches, total_s
    );
    let _ = writeln!(
        md,
        "## Touches until k-means on the spectral embedding recovers the three classes (and keeps them)\n"
    );
    let _ = writeln!(
        md,
        "| descriptor, strategy | touches | paper |\n|---|---|---|"
    );
    let curve_of = |prefix: &str| -> Vec<Option<usize>> {
        ari_curves
            .iter()
            .filter(|(l, _)| l.starts_with(prefix))
            .map(|(_, c)| recovered(c))
            .collect()
    };
    let ord = curve_of("curvature, ordered");
    let rnd = curve_of("curvature, random");
    let zer = curve_of("Zernike, ordered");
    let median = |v: &[Option<usize>]| -> String {
        let mut x: Vec<usize> = v.iter().map(|t| t.unwrap_or(usize::MAX)).collect();
        x.sort_unstable();
        let m = x.get(x.len() / 2).copied().unwrap_or(usize::MAX);
        let never = v.iter().filter(|t| t.is_none()).count();
        let m = if m == usize::MAX {
            "never".into()
        } else {
            m.to_string()
        };
        if v.len() > 1 {
            format!("{m} (median of {} runs; {never} never)", v.len())
        } else {
            m
        }
    };
    let _ = writeln!(
        md,
        "| curvature, ordered | {} | ~4–12 (Fig. 4) |",
        median(&ord)
    );
    let _ = writeln!(
        md,
        "| curvature, random | {} | later than ordered |",
        median(&rnd)
    );
    let _ = writeln!(
        md,
        "| Zernike, ordered | {} | groups by aspect ratio instead |\n",
        median(&zer)
    );
    let settle = |q: &[(usize, f64)]| {
        let last = q.last().map_or(f64::NAN, |x| x.1);
        settles(&ts, |t| {
            q.iter()
                .any(|&(tt, v)| tt == t && (v - last).abs() <= 0.1 * last.abs())
        })
    };
    let _ = writeln!(
        md,
        "## Within/between-category distance quotient (Fig. 7)\n"
    );
    let _ = writeln!(
        md,
        "| strategy | quotient at 0 | at 12 | at {} | settles (within 10 % of the final) after | paper |\n|---|---|---|---|---|---|",
        args.max_touches
    );
    let q_at =
        |q: &[(usize, f64)], t: usize| q.iter().rev().find(|x| x.0 <= t).map_or(f64::NAN, |x| x.1);
    let _ = writeln!(
        md,
        "| ordered | {:.3} | {:.3} | {:.3} | {} | ~10 |",
        q_at(&q_ordered, 0),
        q_at(&q_ordered, 12),
        q_at(&q_ordered, final_t),
        fmt(settle(&q_ordered))
    );
    let _ = writeln!(
        md,
        "| random (mean) | {:.3} | {:.3} | {:.3} | {} | ≥ 25 |\n",
        q_at(&q_random, 0),
        q_at(&q_random, 12),
        q_at(&q_random, final_t),
        fmt(settle(&q_random))
    );
    let _ = writeln!(
        md,
        "## Accuracy against the true shape (beyond the paper)\n"
    );
    let _ = writeln!(
        md,
        "| touches | Chamfer ordered, mm | Chamfer random, mm | IoU ordered | IoU random |\n|---|---|---|---|---|"
    );
    for (t, v) in acc
        .iter()
        .filter(|(t, _)| [0, 1, 4, 12, 25, 54].contains(t) || *t == final_t)
    {
        let _ = writeln!(
            md,
            "| {t} | {:.2} | {:.2} | {:.3} | {:.3} |",
            v[0], v[1], v[2], v[3]
        );
    }
    let _ = writeln!(md, "\n## Per object (ordered, all touches)\n");
    let _ = writeln!(
        md,
        "| object | category | touches | Chamfer 0 → all, mm | IoU 0 → all | run s |\n|---|---|---|---|---|---|"
    );
    for r in &ordered {
        let (a, b) = (&r.checkpoints[0], r.last());
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.1} → {:.1} | {:.3} → {:.3} | {:.0} |",
            PAPER_OBJECTS[r.object],
            CATEGORIES[classes[r.object]],
            b.touches,
            a.chamfer_mm,
            b.chamfer_mm,
            a.iou,
            b.iou,
            r.seconds
        );
    }
    std::fs::write(args.out.join("table.md"), &md)?;
    println!("{md}");
    eprintln!(
        "wrote convergence, embeddings, similarity, quotient, accuracy (CSV + PNG), ari.csv, references.json and table.md in {}",
        args.out.display()
    );
    Ok(())
}
