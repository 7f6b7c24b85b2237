//! `glance vvs keypoints`: builds the model keypoint database of a robot (paper C, Section
//! III-C.3) — ORB keypoints on shaded renders of its tracking mesh from many viewpoints and
//! joint configurations — for `glance vvs track --keypoints` and `pose.keypoint_database`.

use std::path::PathBuf;

use anyhow::Context;
use glance::render::{PinholeCamera, RenderScene};
use glance::vvs::keypoints::{DatabaseParams, KeypointDatabase, sample_configurations};

use super::robot_args::RobotArgs;

/// Arguments of `glance vvs keypoints`.
#[derive(clap::Args, Debug)]
pub struct KeypointsArgs {
    /// The robot (`--joints` is the first configuration rendered).
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Render the mesh simplified to within this many millimetres (the tracker's default
    /// tracking mesh; 0: the full mesh).
    #[arg(long, default_value_t = 1.0)]
    pub simplify_mm: f32,
    /// Joint configurations to render: the robot's home (or `--joints`) and random ones in
    /// the middle half of each joint's range.
    #[arg(long, default_value_t = 8)]
    pub configurations: usize,
    /// Views per configuration, random around the robot.
    #[arg(long, default_value_t = 48)]
    pub views: usize,
    /// Camera distance range, m.
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"], default_values_t = [1.2, 2.4])]
    pub distance: Vec<f64>,
    /// Random seed of the configurations and views.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Output file.
    #[arg(long, short, default_value = "keypoints.glkp")]
    pub out: PathBuf,
}

/// Builds and writes the database.
pub fn run(args: &KeypointsArgs) -> anyhow::Result<()> {
    let robot = args.robot.load()?;
    let mut scene = RenderScene::from_robot(&robot);
    if args.simplify_mm > 0.0 {
        scene = scene.simplified(args.simplify_mm * 1e-3).0;
    }
    let mut configs = sample_configurations(&robot, args.configurations.max(1), args.seed);
    if !args.robot.joints.is_empty() {
        configs[0] = args.robot.joints_for(&robot)?;
    }
    let (lo, hi) = (args.distance[0], args.distance[1]);
    anyhow::ensure!(
        lo > 0.0 && hi >= lo,
        "--distance {lo} {hi}: need 0 < MIN ≤ MAX"
    );
    let params = DatabaseParams {
        views: args.views,
        distance_m: (lo, hi),
        seed: args.seed,
        ..DatabaseParams::default()
    };
    let t0 = std::time::Instant::now();
    let mut shown = 0;
    let db = KeypointDatabase::build(
        &robot,
        &scene,
        &PinholeCamera::kinect_640x480(),
        &configs,
        &params,
        |done, total| {
            let pct = 100 * done / total.max(1);
            if pct >= shown + 10 || done == total {
                shown = pct;
                eprintln!("rendered {done} of {total} views ({pct} %)");
            }
        },
    );
    db.save(&args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "{}: {} keypoints of {} from {} renders in {:.1} s",
        args.out.display(),
        db.keypoints.len(),
        robot.name,
        configs.len() * args.views,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
