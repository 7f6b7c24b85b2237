//! `glance experiment vvs`: paper C's Table I in simulation. For each robot (the embedded
//! one, and any `--urdf`), five joint configurations × N initial offsets, tracked with 2-D
//! features only and with 2-D + 3-D features from the simulated Kinect (noise, missing depth,
//! a table and an object the model lacks). Writes `trials.csv`, `table.md` next to the
//! paper's numbers, `outlines_<robot>.png` (initial outline red, final green, over the
//! camera image, as in the paper's Fig. 3–4), and the convergence study of Fig. 5
//! (`convergence.csv`, `convergence_<robot>.png`).

use std::io::BufWriter;
use std::path::PathBuf;

use anyhow::Context;
use glam::{DAffine3, DQuat, DVec3};
use glance::model::{RobotModel, embedded_robot, embedded_robot_fine, load_urdf};
use glance::render::{Rasterizer, RenderScene, RenderTarget, look_at};
use glance::vvs::keypoints::{
    DatabaseParams, KeypointDatabase, KeypointParams, sample_configurations,
};
use glance::vvs::{DepthMatch, Estimate, Sampling, ServoParams, Tracker, TrackerInput};
use glance_ipc::RgbdFrame;
use glance_sim::camera_sim::{CameraSim, Shading};
use rand::{Rng, SeedableRng, rngs::SmallRng};
use serde::Serialize;

mod tables;

/// Arguments of `glance experiment vvs`.
#[derive(clap::Args, Debug)]
pub struct ExperimentVvsArgs {
    /// Output folder.
    #[arg(long, default_value = "experiment-vvs")]
    pub out: PathBuf,
    /// Also run on this robot (e.g. the KUKA iiwa's URDF).
    #[arg(long)]
    pub urdf: Vec<PathBuf>,
    /// Initial offsets per joint configuration.
    #[arg(long, default_value_t = 10)]
    pub offsets: usize,
    /// Largest initial translation offset, mm (uniform in magnitude, random direction).
    #[arg(long, default_value_t = 50.0)]
    pub max_offset_mm: f64,
    /// Largest initial rotation offset, degrees.
    #[arg(long, default_value_t = 5.0)]
    pub max_offset_deg: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Table I over this many seeds (`--seed`, `--seed` + 1, …; each its own configurations,
    /// offsets, camera noise and keypoint database), pooled: one seed's 50 runs move by about
    /// ±0.1° of rotation with any last-bit change of the renders. The joint study is pooled
    /// the same way; the convergence study runs on the first seed.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub seeds: u64,
    /// Runs per level of the convergence study (paper C, Fig. 5: rotation only,
    /// translation only and both, 2–10 cm and 2–10°); 0 skips it.
    #[arg(long, default_value_t = 10)]
    pub convergence_runs: usize,
    /// Runs per joint configuration of the joint study (paper C: camera pose known, every
    /// arm joint off by up to `--joint-error-deg`, the joints estimated); 0 skips it.
    #[arg(long, default_value_t = 4)]
    pub joint_runs: usize,
    /// Joint study: a correction of this many degrees costs as much as a one-pixel error on
    /// every match (the prior that holds joints the image cannot see at their measured values).
    /// Weaker than the tracker's default: here every measured joint is up to 5° wrong, and a
    /// stronger prior holds the joints the image does fix near those wrong values too.
    #[arg(long, default_value_t = 90.0)]
    pub joint_prior_deg: f64,
    /// Joint study: the prior's allowance in the first iteration, degrees, doubling every
    /// iteration up to `--joint-prior-deg` (`ServoParams::joint_prior_start_deg`; inf: the
    /// full allowance throughout).
    #[arg(long, default_value_t = ServoParams::default().joint_prior_start_deg)]
    pub joint_prior_start_deg: f64,
    /// Joint study: edge points and surface points sampled per rendering (each). More points
    /// than for the pose: a distal joint is seen through a small part of the image.
    #[arg(long, default_value_t = 4000)]
    pub joint_points: usize,
    /// Joint study: a joint counts as observable in a view when its Cramér–Rao bound at the
    /// truth, for one pixel of noise per match, is at most this, degrees.
    #[arg(long, default_value_t = 0.5)]
    pub observable_bound_deg: f64,
    /// Joint study: largest initial error of each arm joint, degrees (uniform in ±this); 0
    /// starts at the truth, which shows where the features' minimum lies.
    #[arg(long, default_value_t = 5.0)]
    pub joint_error_deg: f64,
    /// Joint study: the features used (an ablation: which of them biases the joints).
    #[arg(long, value_enum, default_value_t = JointFeatures::Both)]
    pub joint_features: JointFeatures,
    /// Joint study: spread the points evenly over the robot, as for the pose, rather than an
    /// equal share per link (the baseline of the per-link sampling).
    #[arg(long)]
    pub even_sampling: bool,
    /// Coarse to fine: the first iteration searches this many times farther for matches,
    /// shrinking by 0.6 per iteration (1: the fixed search radius), as `glanced` does when it
    /// starts from its guess.
    #[arg(long, default_value_t = glance::vvs::COARSE_SEARCH_FROM_GUESS)]
    pub coarse_search: f32,
    /// With 2-D + 3-D features (Table I, the convergence study and the joint study): once
    /// converged, refine with the edge residuals weighted by this (`ServoParams::
    /// refine_edge_weight`, the tracker's default; 1 with `--depth-match nearest`: no
    /// refinement, the baseline).
    #[arg(long, default_value_t = ServoParams::default().refine_edge_weight)]
    pub refine_edge_weight: f64,
    /// With 2-D + 3-D features: how surface points find their observed points
    /// (`ServoParams::depth_match`, the tracker's default; `nearest` throughout is paper C's
    /// 3-D distance and the baseline).
    #[arg(long, value_enum, default_value_t = ServoParams::default().depth_match)]
    pub depth_match: DepthMatch,
    /// Draw the simulated camera's images in flat colours instead of Lambert shading (an
    /// ablation: the shading moves the image edges of curved links inward).
    #[arg(long)]
    pub flat_shading: bool,
    /// Without keypoints (paper C, III-C.3): start every run from its initial offset rather
    /// than from the keypoints' pose.
    #[arg(long)]
    pub no_keypoints: bool,
    /// Keypoint database: joint configurations rendered (random, not the test ones).
    #[arg(long, default_value_t = 8)]
    pub keypoint_configurations: usize,
    /// Keypoint database: views rendered per configuration.
    #[arg(long, default_value_t = 48)]
    pub keypoint_views: usize,
}

/// A run from the initial estimate `start`: from it and, with keypoints, from their pose
/// too, keeping the better end (what `glanced` does from its guess).
fn estimate_from(tracker: &mut Tracker, start: DAffine3, q: &[f64]) -> anyhow::Result<Estimate> {
    let mut e = Estimate::with_joints(q.len());
    if let Some((k, chosen)) = tracker.estimate_from_guess(start, q, &mut e)? {
        tracing::debug!(
            detected = k.detected,
            matches = k.matches,
            inliers = k.inliers,
            rms_px = k.rms_px,
            chosen,
            "keypoint start"
        );
    }
    Ok(e)
}

/// Features of the joint study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum JointFeatures {
    /// Edges and depth points, as the tracker uses them.
    Both,
    /// Edge points only (2-D).
    Edges,
    /// Depth points only (3-D).
    Depth,
}

/// Joints in the paper's joint experiment (its KUKA's first six), for the comparison column.
const PAPER_JOINTS: usize = 6;

/// One run of the joint study.
#[derive(Debug, Serialize)]
struct JointRun {
    robot: String,
    seed: u64,
    config: usize,
    initial_rms_deg: f64,
    final_rms_deg: f64,
    /// Arm joints this image fixes: Cramér–Rao bound at the truth within `--observable-bound-deg`.
    observable_joints: usize,
    /// Final RMS error of those joints, degrees.
    final_rms_observable_deg: f64,
    iterations: u32,
    /// Final RMS error of the arm joints below 1°.
    success: bool,
    /// Final RMS error of the observable arm joints below 1°.
    success_observable: bool,
    /// Final RMS error of the first six joints (the paper's set: its KUKA estimated six of
    /// seven), degrees, whatever the view fixes.
    final_rms_first6_deg: f64,
    /// That RMS below 1°.
    success_first6: bool,
    /// Each arm joint's initial error, degrees, `;`-separated.
    initial_errors_deg: String,
    /// Each arm joint's final error, degrees, `;`-separated.
    final_errors_deg: String,
    /// Each arm joint's Cramér–Rao bound at the truth for one pixel of noise, degrees,
    /// `;`-separated (`inf`: not fixed by the image at all).
    bounds_deg: String,
}

/// The first `k` joints' errors of `v` against `truth`, degrees, `;`-separated.
fn errors_deg(v: &[f64], truth: &[f64], k: usize) -> String {
    let e: Vec<String> = v
        .iter()
        .zip(truth)
        .take(k)
        .map(|(a, b)| format!("{:.3}", (a - b).to_degrees()))
        .collect();
    e.join(";")
}

/// One level of the convergence study.
#[derive(Debug, Serialize)]
struct Level {
    robot: String,
    kind: &'static str,
    translation_mm: f64,
    rotation_deg: f64,
    runs: usize,
    converged: usize,
}

/// Paper C, Fig. 5 as lines: the share of converged runs against the initial error.
fn convergence_plot(path: &std::path::Path, robot: &str, levels: &[&Level]) -> anyhow::Result<()> {
    use plotters::prelude::*;
    super::plot::register_font();
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{robot}: convergence from initial errors (2-D + 3-D)"),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..11.0, 0.0..105.0)?;
    chart
        .configure_mesh()
        .x_desc("initial error: cm (translation) and degrees (rotation)")
        .y_desc("converged, %")
        .label_style(("sans-serif", 15))
        .draw()?;
    for (kind, colour) in [
        ("rotation", RGBColor(200, 40, 40)),
        ("translation", RGBColor(40, 90, 200)),
        ("both", RGBColor(30, 150, 60)),
    ] {
        let pts: Vec<(f64, f64)> = levels
            .iter()
            .filter(|l| l.kind == kind)
            .map(|l| {
                let x = if kind == "translation" {
                    l.translation_mm / 10.0
                } else {
                    l.rotation_deg
                };
                (x, 100.0 * l.converged as f64 / l.runs.max(1) as f64)
            })
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
            .label(kind)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::LowerLeft)
        .draw()?;
    root.present()?;
    Ok(())
}

/// One trial.
#[derive(Debug, Serialize)]
struct Trial {
    robot: String,
    seed: u64,
    config: usize,
    offset: usize,
    features: &'static str,
    initial_mm: f64,
    initial_deg: f64,
    parallel_mm: f64,
    perpendicular_mm: f64,
    rotation_deg: f64,
    iterations: u32,
    converged_flag: bool,
    /// Final error within 20 mm and 2°.
    success: bool,
}

/// Errors of `est` against `truth` (both camera-from-base): translation of the base in the
/// camera frame parallel (x, y) and perpendicular (z) to the image plane, m, and rotation, °.
fn errors(est: &DAffine3, truth: &DAffine3) -> (f64, f64, f64) {
    let d = est.translation - truth.translation;
    let (_, r, _) = (*est * truth.inverse()).to_scale_rotation_translation();
    (
        d.truncate().length(),
        d.z.abs(),
        r.to_axis_angle().1.abs().to_degrees(),
    )
}

fn random_offset(rng: &mut SmallRng, max_m: f64, max_rad: f64) -> DAffine3 {
    let dir = |rng: &mut SmallRng| loop {
        let v = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if (0.01..=1.0).contains(&v.length_squared()) {
            return v.normalize();
        }
    };
    let t = dir(rng) * rng.random_range(0.0..max_m);
    let r = DQuat::from_axis_angle(dir(rng), rng.random_range(0.0..max_rad));
    DAffine3::from_rotation_translation(r, t)
}

/// A joint configuration: each joint within the middle half of its range, hand joints at
/// home (bent, so that no configuration is symmetric about the base axis).
fn configuration(robot: &RobotModel, rng: &mut SmallRng, arm_joints: usize) -> Vec<f64> {
    let mut q = robot.home();
    for (i, j) in robot.movable_joints().enumerate().take(arm_joints) {
        let (lo, hi) = j
            .limits
            .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
        let (c, h) = (0.5 * (lo + hi), 0.25 * (hi - lo));
        q[i] = c + rng.random_range(-h..h);
    }
    // At least a bent elbow.
    if q.len() > 3 && q[3].abs() < 0.5 {
        q[3] = 0.8f64.copysign(q[3] + 1e-9);
    }
    q
}

/// Writes the camera image in grey with the outline of the model at `start` in red and at
/// `end` in green.
fn write_outlines(
    path: &std::path::Path,
    frame: &RgbdFrame,
    scene: &RenderScene,
    poses: &[DAffine3],
    start: &DAffine3,
    end: &DAffine3,
) -> anyhow::Result<()> {
    let camera = glance::render::PinholeCamera::kinect_640x480();
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut img: Vec<u8> = frame.rgb[..3 * w * h]
        .chunks(3)
        .flat_map(|p| {
            let g = ((p[0] as u32 + p[1] as u32 + p[2] as u32) / 3) as u8;
            [g, g, g]
        })
        .collect();
    let mut r = Rasterizer::new(scene);
    let mut t = RenderTarget::new(&camera);
    for (pose, colour) in [(start, [230u8, 40, 40]), (end, [40u8, 220, 60])] {
        r.render(scene, poses, pose, &camera, &mut t);
        t.compute_edges(0.05);
        for (i, &e) in t.edges.iter().enumerate() {
            if e != 0 {
                img[3 * i..3 * i + 3].copy_from_slice(&colour);
            }
        }
    }
    let f = std::fs::File::create(path).with_context(|| format!("writing {}", path.display()))?;
    let mut enc = png::Encoder::new(BufWriter::new(f), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header()?.write_image_data(&img)?;
    Ok(())
}

/// One robot of the experiment: what every seed's runs share.
struct RobotRun<'a> {
    /// Position in the robot list (each robot its own random stream).
    index: usize,
    name: &'a str,
    /// The simulator's model (finer than the tracker's for the embedded robot).
    sim_robot: &'a RobotModel,
    /// The tracker's model and its rendering scene.
    model: &'a RobotModel,
    scene: &'a RenderScene,
    /// Arm joints varied by the configurations.
    arm: usize,
    /// True camera-from-base pose.
    cam: DAffine3,
}

/// One seed's simulated camera, random stream, trackers (2-D and 2-D + 3-D) and the five
/// joint configurations its Table I runs drew.
struct SeedRun {
    seed: u64,
    rng: SmallRng,
    sim: CameraSim,
    trackers: Vec<(&'static str, Tracker)>,
    configs: Vec<Vec<f64>>,
}

impl SeedRun {
    fn new(args: &ExperimentVvsArgs, robot: &RobotRun, seed: u64) -> anyhow::Result<Self> {
        let RobotRun {
            index,
            name,
            sim_robot,
            model,
            scene,
            cam,
            ..
        } = *robot;
        // One random stream per robot: adding a robot leaves the others' runs unchanged.
        let rng =
            SmallRng::seed_from_u64(seed ^ (index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let mut sim = CameraSim::with_robot(sim_robot.clone(), cam, seed);
        if args.flat_shading {
            sim.set_shading(Shading::Flat);
        }
        let camera = *sim.camera();
        let database = (!args.no_keypoints).then(|| {
            let configs = sample_configurations(model, args.keypoint_configurations, seed ^ 0x6b70);
            let params = DatabaseParams {
                views: args.keypoint_views,
                ..DatabaseParams::default()
            };
            let t0 = std::time::Instant::now();
            let db = KeypointDatabase::build(model, scene, &camera, &configs, &params, |_, _| {});
            eprintln!(
                "{name}, seed {seed}: keypoint database of {} keypoints from {} renders in {:.1} s",
                db.keypoints.len(),
                configs.len() * params.views,
                t0.elapsed().as_secs_f64()
            );
            db
        });
        let trackers: Vec<(&'static str, Tracker)> = [("2-D", 0usize), ("2-D + 3-D", 400)]
            .into_iter()
            .map(|(label, surface)| {
                let params = ServoParams {
                    surface_points: surface,
                    refine_edge_weight: args.refine_edge_weight,
                    depth_match: args.depth_match,
                    coarse_search: args.coarse_search,
                    ..ServoParams::default()
                };
                let mut t = Tracker::new(model.clone(), scene.clone(), camera, params);
                if let Some(db) = &database {
                    t.set_keypoints(db.clone(), KeypointParams::default())
                        .context("keypoint database")?;
                }
                Ok((label, t))
            })
            .collect::<anyhow::Result<_>>()?;
        Ok(Self {
            seed,
            rng,
            sim,
            trackers,
            configs: Vec::new(),
        })
    }

    /// The convergence study (paper C, Fig. 5): offsets of growing size in random directions,
    /// the runs spread over the five configurations (tracking quality depends on the
    /// configuration); writes `convergence_<robot>.png`.
    fn convergence(
        &mut self,
        args: &ExperimentVvsArgs,
        robot: &RobotRun,
        frame: &mut RgbdFrame,
        levels: &mut Vec<Level>,
    ) -> anyhow::Result<()> {
        let RobotRun { name, cam, .. } = *robot;
        let Self {
            rng,
            sim,
            trackers,
            configs,
            ..
        } = self;
        // Fig. 5: offsets of growing size in random directions, the runs spread over the
        // five configurations (tracking quality depends on the configuration).
        let tracker = &mut trackers[1].1;
        let mut current = usize::MAX;
        for kind in ["rotation", "translation", "both"] {
            for step in 1..=5 {
                let size = 2.0 * step as f64; // cm and degrees
                let (t, r) = match kind {
                    "rotation" => (0.0, size),
                    "translation" => (size * 10.0, 0.0),
                    _ => (size * 10.0, size),
                };
                let mut ok = 0;
                for run in 0..args.convergence_runs {
                    let c = run % configs.len();
                    if c != current {
                        sim.render_into(&configs[c], frame);
                        tracker.set_image(TrackerInput {
                            rgb: frame.rgb_image(),
                            depth: frame.depth_image(),
                            depth_scale: frame.depth_scale as f32,
                        })?;
                        current = c;
                    }
                    let q = &configs[c];
                    // Exactly this size, random directions.
                    let dir = |rng: &mut SmallRng| {
                        DVec3::new(
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                        )
                        .normalize_or(DVec3::X)
                    };
                    let start = DAffine3::from_rotation_translation(
                        DQuat::from_axis_angle(dir(rng), r.to_radians()),
                        dir(rng) * t * 1e-3,
                    ) * cam;
                    let e = estimate_from(tracker, start, q)?;
                    let (par, perp, rot) = errors(&e.camera_from_base, &cam);
                    ok += usize::from((par * par + perp * perp).sqrt() < 0.02 && rot < 2.0);
                }
                levels.push(Level {
                    robot: name.to_string(),
                    kind,
                    translation_mm: t,
                    rotation_deg: r,
                    runs: args.convergence_runs,
                    converged: ok,
                });
            }
        }
        let mine: Vec<&Level> = levels.iter().filter(|l| l.robot == name).collect();
        convergence_plot(
            &args.out.join(format!("convergence_{name}.png")),
            name,
            &mine,
        )?;
        eprintln!("{name}: convergence study done");
        Ok(())
    }

    /// Table I for this seed: five configurations × `--offsets` starts, both feature sets,
    /// into `trials`; the edges' bias at the true pose of each configuration into
    /// `edge_bias` when given. The first seed also draws the outlines of its first run.
    fn table(
        &mut self,
        args: &ExperimentVvsArgs,
        robot: &RobotRun,
        frame: &mut RgbdFrame,
        trials: &mut Vec<Trial>,
        mut edge_bias: Option<&mut Vec<(String, f64)>>,
    ) -> anyhow::Result<()> {
        let RobotRun {
            name,
            model,
            scene,
            arm,
            cam,
            ..
        } = *robot;
        let Self {
            seed,
            rng,
            sim,
            trackers,
            configs,
        } = self;
        for c in 0..5 {
            let q = configuration(model, rng, arm);
            configs.push(q.clone());
            sim.render_into(&q, frame);
            let input = TrackerInput {
                rgb: frame.rgb_image(),
                depth: frame.depth_image(),
                depth_scale: frame.depth_scale as f32,
            };
            for (_, t) in trackers.iter_mut() {
                t.set_image(input)?;
            }
            // The edges' bias: mean edge residual at the true pose (the Huber core only).
            let at_truth: Vec<f64> = trackers[1]
                .1
                .residuals_at(cam, &q)
                .into_iter()
                .filter(|m| m.edge && m.residual_px.abs() < 3.0)
                .map(|m| m.residual_px)
                .collect();
            if let Some(bias) = edge_bias.as_deref_mut() {
                bias.push((
                    name.to_string(),
                    at_truth.iter().sum::<f64>() / at_truth.len().max(1) as f64,
                ));
            }
            for o in 0..args.offsets {
                let start = random_offset(
                    rng,
                    args.max_offset_mm * 1e-3,
                    args.max_offset_deg.to_radians(),
                ) * cam;
                let (p0, z0, r0) = errors(&start, &cam);
                for (label, t) in trackers.iter_mut() {
                    let e = estimate_from(t, start, &q)?;
                    let (par, perp, rot) = errors(&e.camera_from_base, &cam);
                    if c == 0 && o == 0 && *label == "2-D + 3-D" && *seed == args.seed {
                        write_outlines(
                            &args.out.join(format!("outlines_{name}.png")),
                            frame,
                            scene,
                            &model.forward_kinematics(&q),
                            &start,
                            &e.camera_from_base,
                        )?;
                    }
                    trials.push(Trial {
                        robot: name.to_string(),
                        seed: *seed,
                        config: c,
                        offset: o,
                        features: label,
                        initial_mm: (p0 * p0 + z0 * z0).sqrt() * 1e3,
                        initial_deg: r0,
                        parallel_mm: par * 1e3,
                        perpendicular_mm: perp * 1e3,
                        rotation_deg: rot,
                        iterations: e.iterations,
                        converged_flag: e.converged,
                        success: (par * par + perp * perp).sqrt() < 0.02 && rot < 2.0,
                    });
                }
            }
            eprintln!("{name}, seed {seed}: configuration {} of 5 done", c + 1);
        }
        Ok(())
    }
    /// The joint study for this seed (after its Table I, whose configurations it uses): the
    /// camera pose known, every arm joint off by up to `--joint-error-deg`, into `joint_runs`.
    fn joints(
        &mut self,
        args: &ExperimentVvsArgs,
        robot: &RobotRun,
        frame: &mut RgbdFrame,
        joint_runs: &mut Vec<JointRun>,
    ) -> anyhow::Result<()> {
        let RobotRun {
            name,
            model,
            scene,
            arm,
            cam,
            ..
        } = *robot;
        let Self {
            seed,
            rng,
            sim,
            configs,
            ..
        } = self;
        let camera = *sim.camera();
        let params = ServoParams {
            estimate_joints: true,
            estimated_joints: Some(arm),
            estimate_pose: false,
            joint_prior_deg: args.joint_prior_deg,
            joint_prior_start_deg: args.joint_prior_start_deg,
            edge_points: match args.joint_features {
                JointFeatures::Depth => 0,
                _ => args.joint_points,
            },
            surface_points: match args.joint_features {
                JointFeatures::Edges => 0,
                _ => args.joint_points,
            },
            refine_edge_weight: args.refine_edge_weight,
            depth_match: args.depth_match,
            sampling: if args.even_sampling {
                Sampling::Even
            } else {
                Sampling::PerLink
            },
            ..ServoParams::default()
        };
        let mut tracker = Tracker::new(model.clone(), scene.clone(), camera, params);
        for (c, q) in configs.iter().enumerate() {
            sim.render_into(q, frame);
            tracker.set_image(TrackerInput {
                rgb: frame.rgb_image(),
                depth: frame.depth_image(),
                depth_scale: frame.depth_scale as f32,
            })?;
            let bounds = tracker.joint_bounds(cam, q).unwrap_or_default();
            let bounds_deg: Vec<String> = bounds
                .iter()
                .map(|b| format!("{:.3}", b.to_degrees()))
                .collect();
            let bounds_deg = bounds_deg.join(";");
            let seen: Vec<bool> = (0..arm)
                .map(|j| {
                    bounds
                        .get(j)
                        .is_some_and(|b| b.to_degrees() <= args.observable_bound_deg)
                })
                .collect();
            for _ in 0..args.joint_runs {
                let mut start = q.clone();
                for s in start.iter_mut().take(arm) {
                    // Drawn even for a start at the truth, so that the configurations and
                    // the later draws stay the same.
                    let u = rng.random_range(-1.0f64..1.0);
                    *s += (u * args.joint_error_deg).to_radians();
                }
                // RMS over the first `k` joints.
                let rms_of = |v: &[f64], k: usize| {
                    (v.iter()
                        .zip(q)
                        .take(k)
                        .map(|(a, b)| (a - b).powi(2))
                        .sum::<f64>()
                        / k.max(1) as f64)
                        .sqrt()
                        .to_degrees()
                };
                let rms = |v: &[f64]| rms_of(v, arm);
                let observable = seen.iter().filter(|&&o| o).count();
                // RMS over the observable joints only.
                let rms_seen = |v: &[f64]| {
                    let sum: f64 = v
                        .iter()
                        .zip(q)
                        .zip(&seen)
                        .filter(|(_, o)| **o)
                        .map(|((a, b), _)| (a - b).powi(2))
                        .sum();
                    (sum / observable.max(1) as f64).sqrt().to_degrees()
                };
                let e = tracker.estimate(cam, &start)?;
                let (fin, fin_seen) = (rms(&e.joints), rms_seen(&e.joints));
                let fin_first6 = rms_of(&e.joints, arm.min(PAPER_JOINTS));
                joint_runs.push(JointRun {
                    robot: name.to_string(),
                    seed: *seed,
                    config: c,
                    initial_rms_deg: rms(&start),
                    final_rms_deg: fin,
                    observable_joints: observable,
                    final_rms_observable_deg: fin_seen,
                    iterations: e.iterations,
                    success: fin < 1.0,
                    // A view that fixes no joint tells nothing: not a success.
                    success_observable: observable > 0 && fin_seen < 1.0,
                    final_rms_first6_deg: fin_first6,
                    success_first6: fin_first6 < 1.0,
                    initial_errors_deg: errors_deg(&start, q, arm),
                    final_errors_deg: errors_deg(&e.joints, q, arm),
                    bounds_deg: bounds_deg.clone(),
                });
            }
        }
        eprintln!("{name}: joint study done");
        Ok(())
    }
}

/// "seed N", or "seeds A–B pooled (each its own …)" with what each seed draws afresh.
fn seeds_text(args: &ExperimentVvsArgs, each_its_own: &str) -> String {
    if args.seeds == 1 {
        format!("seed {}", args.seed)
    } else {
        format!(
            "seeds {}–{} pooled (each its own {each_its_own})",
            args.seed,
            args.seed + args.seeds - 1
        )
    }
}

/// Runs `glance experiment vvs`.
pub fn run(args: &ExperimentVvsArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    // (name, simulator's model, tracker's model, arm joints to vary)
    let mut robots: Vec<(String, RobotModel, RobotModel, usize)> = vec![(
        "embedded".into(),
        embedded_robot_fine(),
        embedded_robot(),
        7,
    )];
    for u in &args.urdf {
        let r = load_urdf(u, &[])?;
        let n = r.dof();
        robots.push((r.name.clone(), r.clone(), r, n));
    }
    let mut trials = Vec::new();
    let mut levels: Vec<Level> = Vec::new();
    let mut joint_runs: Vec<JointRun> = Vec::new();
    // (robot, mean edge residual at the true pose) per configuration.
    let mut edge_bias: Vec<(String, f64)> = Vec::new();
    let mut frame = RgbdFrame::boxed_zeroed();
    let cam = look_at(DVec3::new(1.5, 0.9, 1.1), DVec3::new(0.1, 0.0, 0.55))
        .context("camera placement")?;
    for (index, (name, sim_robot, model, arm)) in robots.iter().enumerate() {
        let mut scene = RenderScene::from_robot(model);
        if model.visual_triangle_count() > 20_000 {
            scene = scene.simplified(0.001).0;
        }
        let robot = RobotRun {
            index,
            name,
            sim_robot,
            model,
            scene: &scene,
            arm: *arm,
            cam,
        };
        let mut first = SeedRun::new(args, &robot, args.seed)?;
        first.table(args, &robot, &mut frame, &mut trials, Some(&mut edge_bias))?;
        if args.convergence_runs > 0 {
            first.convergence(args, &robot, &mut frame, &mut levels)?;
        }
        if args.joint_runs > 0 {
            first.joints(args, &robot, &mut frame, &mut joint_runs)?;
        }
        for k in 1..args.seeds {
            let mut other = SeedRun::new(args, &robot, args.seed + k)?;
            other.table(args, &robot, &mut frame, &mut trials, None)?;
            if args.joint_runs > 0 {
                other.joints(args, &robot, &mut frame, &mut joint_runs)?;
            }
        }
    }
    let mut w = csv::Writer::from_path(args.out.join("trials.csv"))?;
    for t in &trials {
        w.serialize(t)?;
    }
    w.flush()?;
    let mut md = String::new();
    let names: Vec<(&str, usize)> = robots
        .iter()
        .map(|(name, _, _, arm)| (name.as_str(), *arm))
        .collect();
    // Table I (none with `--offsets 0`, which runs the other studies only).
    if !trials.is_empty() {
        tables::table_one(&mut md, args, &names, &trials, &edge_bias)?;
    }
    if !levels.is_empty() {
        let mut w = csv::Writer::from_path(args.out.join("convergence.csv"))?;
        for l in &levels {
            w.serialize(l)?;
        }
        w.flush()?;
        tables::convergence(&mut md, &names, &levels)?;
    }
    if !joint_runs.is_empty() {
        let mut w = csv::Writer::from_path(args.out.join("joints.csv"))?;
        for r in &joint_runs {
            w.serialize(r)?;
        }
        w.flush()?;
        tables::joints(&mut md, args, &names, &joint_runs)?;
    }
    std::fs::write(args.out.join("table.md"), &md)?;
    print!("{md}");
    println!("wrote {}", args.out.display());
    Ok(())
}
