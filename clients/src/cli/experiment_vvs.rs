//! `glance experiment vvs`: paper C's Table I in simulation. For each robot (the embedded
//! one, and any `--urdf`), five joint configurations × N initial offsets, tracked with 2-D
//! features only and with 2-D + 3-D features from the simulated Kinect (noise, missing depth,
//! a table and an object the model lacks). Writes `trials.csv`, `table.md` next to the
//! paper's numbers, and `outlines_<robot>.png` (initial outline red, final green, over the
//! camera image, as in the paper's Fig. 3–4).

use std::fmt::Write as _;
use std::io::BufWriter;
use std::path::PathBuf;

use anyhow::Context;
use glam::{DAffine3, DQuat, DVec3};
use glance::model::{RobotModel, embedded_robot, embedded_robot_fine, load_urdf};
use glance::render::{Rasterizer, RenderScene, RenderTarget, look_at};
use glance::vvs::{ServoParams, Tracker, TrackerInput};
use glance_ipc::RgbdFrame;
use glance_sim::camera_sim::CameraSim;
use rand::{Rng, SeedableRng, rngs::SmallRng};
use serde::Serialize;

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
}

/// One trial.
#[derive(Debug, Serialize)]
struct Trial {
    robot: String,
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
    let mut rng = SmallRng::seed_from_u64(args.seed);
    let mut trials = Vec::new();
    let mut frame = RgbdFrame::boxed_zeroed();
    let cam = look_at(DVec3::new(1.5, 0.9, 1.1), DVec3::new(0.1, 0.0, 0.55))
        .context("camera placement")?;
    for (name, sim_robot, model, arm) in &robots {
        let mut sim = CameraSim::with_robot(sim_robot.clone(), cam, args.seed);
        let mut scene = RenderScene::from_robot(model);
        if model.visual_triangle_count() > 20_000 {
            scene = scene.simplified(0.001).0;
        }
        let camera = *sim.camera();
        let mut trackers: Vec<(&'static str, Tracker)> = [("2-D", 0usize), ("2-D + 3-D", 400)]
            .into_iter()
            .map(|(label, surface)| {
                let params = ServoParams {
                    surface_points: surface,
                    ..ServoParams::default()
                };
                (
                    label,
                    Tracker::new(model.clone(), scene.clone(), camera, params),
                )
            })
            .collect();
        for c in 0..5 {
            let q = configuration(model, &mut rng, *arm);
            sim.render_into(&q, &mut frame);
            let n = (camera.width * camera.height) as usize;
            let input = TrackerInput {
                rgb: &frame.rgb[..3 * n],
                depth: &frame.depth[..n],
                depth_scale: frame.depth_scale as f32,
            };
            for (_, t) in &mut trackers {
                t.set_image(input)?;
            }
            for o in 0..args.offsets {
                let start = random_offset(
                    &mut rng,
                    args.max_offset_mm * 1e-3,
                    args.max_offset_deg.to_radians(),
                ) * cam;
                let (p0, z0, r0) = errors(&start, &cam);
                for (label, t) in &mut trackers {
                    let e = t.estimate(start, &q)?;
                    let (par, perp, rot) = errors(&e.camera_from_base, &cam);
                    if c == 0 && o == 0 && *label == "2-D + 3-D" {
                        write_outlines(
                            &args.out.join(format!("outlines_{name}.png")),
                            &frame,
                            &scene,
                            &model.forward_kinematics(&q),
                            &start,
                            &e.camera_from_base,
                        )?;
                    }
                    trials.push(Trial {
                        robot: name.clone(),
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
            eprintln!("{name}: configuration {} of 5 done", c + 1);
        }
    }
    let mut w = csv::Writer::from_path(args.out.join("trials.csv"))?;
    for t in &trials {
        w.serialize(t)?;
    }
    w.flush()?;
    let mut md = String::from(
        "# Paper C, Table I, in simulation\n\n\
         Errors of the robot base in the camera frame after tracking: the share of runs that \
         ended within 20 mm and 2° (\"success\"), the mean errors of those runs, and the \
         median over all runs; the paper's KUKA numbers (simulation) for comparison. Command: \
         `glance experiment vvs`.\n\n\
         | robot | features | success | parallel | perpendicular | rotation | median of all runs | iterations | paper: parallel / perpendicular / rotation |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (name, ..) in &robots {
        for (label, paper) in [
            ("2-D", "11.3 mm / 40.1 mm / 1.01°"),
            ("2-D + 3-D", "9.8 mm / 9.2 mm / 0.63°"),
        ] {
            let all: Vec<&Trial> = trials
                .iter()
                .filter(|t| &t.robot == name && t.features == label)
                .collect();
            let ok: Vec<&&Trial> = all.iter().filter(|t| t.success).collect();
            let mean = |f: &dyn Fn(&Trial) -> f64, unit: &str, digits: usize| {
                if ok.is_empty() {
                    "—".to_string()
                } else {
                    let m = ok.iter().map(|t| f(t)).sum::<f64>() / ok.len() as f64;
                    format!("{m:.digits$}{unit}")
                }
            };
            let median = |f: &dyn Fn(&Trial) -> f64| {
                let mut v: Vec<f64> = all.iter().map(|t| f(t)).collect();
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
            };
            writeln!(
                md,
                "| {name} | {label} | {}/{} | {} | {} | {} | {:.1} mm / {:.1} mm / {:.2}° | {:.1} | {paper} |",
                ok.len(),
                all.len(),
                mean(&|t| t.parallel_mm, " mm", 1),
                mean(&|t| t.perpendicular_mm, " mm", 1),
                mean(&|t| t.rotation_deg, "°", 2),
                median(&|t| t.parallel_mm),
                median(&|t| t.perpendicular_mm),
                median(&|t| t.rotation_deg),
                all.iter().map(|t| t.iterations as f64).sum::<f64>() / all.len().max(1) as f64,
            )?;
        }
    }
    writeln!(
        md,
        "\nInitial offsets: translation up to {} mm, rotation up to {}°, uniform in magnitude, random directions; seed {}.",
        args.max_offset_mm, args.max_offset_deg, args.seed
    )?;
    std::fs::write(args.out.join("table.md"), &md)?;
    print!("{md}");
    println!("wrote {}", args.out.display());
    Ok(())
}
