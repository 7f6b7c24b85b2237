//! `glance vvs track`: offline virtual visual servoing of a recorded RGB-D sequence — an
//! RGB-D folder (`camera.toml`, `frames.csv`, colour and 16-bit depth PNGs; see `glance
//! camera snapshot`) or an MCAP recording from `glance record` (its camera frames, and its
//! joint states when it has them) — writing one pose per frame as CSV and JSON.

use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use glam::{DQuat, DVec3};
use glance::render::{PinholeCamera, RenderScene};
use glance::vvs::keypoints::{KeypointDatabase, KeypointParams};
use glance::vvs::{DepthMatch, ServoParams, Tracker, TrackerInput};
use serde::{Deserialize, Serialize};

use super::render::look_at;
use super::robot_args::RobotArgs;

/// Arguments of `glance vvs track`.
#[derive(clap::Args, Debug)]
pub struct TrackArgs {
    /// RGB-D folder (camera.toml, frames.csv, PNGs) or MCAP recording (`.mcap`, from `glance
    /// record`; the joint states nearest each frame are used when it has them).
    #[arg(long)]
    pub input: PathBuf,
    /// The robot and its joints.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Initial guess: camera position in the robot base frame, m.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub eye: Vec<f64>,
    /// Initial guess: the point the camera looks at, m.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub target: Vec<f64>,
    /// Track with a mesh simplified to within this many millimetres (0: the full mesh).
    #[arg(long, default_value_t = 1.0)]
    pub simplify_mm: f32,
    /// 2-D edge features only (no depth).
    #[arg(long)]
    pub no_depth: bool,
    /// With depth: how model surface points find their observed points (`nearest`: paper C's
    /// 3-D distance throughout; the default refines on the points' own pixels once converged).
    #[arg(long, value_enum, default_value_t = ServoParams::default().depth_match)]
    pub depth_match: DepthMatch,
    /// Also estimate joint-angle corrections.
    #[arg(long)]
    pub estimate_joints: bool,
    /// Iterations at most per frame.
    #[arg(long, default_value_t = 30)]
    pub max_iterations: u32,
    /// Output CSV (a JSON file with the same stem is written beside it).
    #[arg(long, short, default_value = "poses.csv")]
    pub out: PathBuf,
    /// Model keypoint database (`glance vvs keypoints`): the first frame, and each after a
    /// lost one, is servoed from the keypoints' pose as well as from `--eye`/`--target` (or
    /// the last estimate), the better end kept.
    #[arg(long)]
    pub keypoints: Option<PathBuf>,
}

/// `camera.toml` of an RGB-D folder.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraToml {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: u32,
    height: u32,
    depth_scale: f64,
}

/// One row of `frames.csv`.
#[derive(Debug, Deserialize)]
struct FrameRow {
    frame: u64,
    seq: u64,
    source_stamp_ns: u64,
    color: String,
    depth: String,
}

/// One tracked frame, as written.
#[derive(Debug, Serialize)]
struct PoseRow {
    frame: u64,
    seq: u64,
    source_stamp_ns: u64,
    /// Camera position in the robot base frame, m.
    x: f64,
    y: f64,
    z: f64,
    /// Camera orientation in the robot base frame (x, y, z, w).
    qx: f64,
    qy: f64,
    qz: f64,
    qw: f64,
    residual_px: f64,
    iterations: u32,
    converged: bool,
    inlier_ratio: f64,
    edge_matches: usize,
    depth_matches: usize,
}

fn read_png(path: &Path, colour: bool) -> anyhow::Result<(u32, u32, Vec<u8>)> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut dec = png::Decoder::new(BufReader::new(file));
    dec.set_transformations(png::Transformations::IDENTITY);
    let mut reader = dec
        .read_info()
        .with_context(|| format!("{}: not a PNG", path.display()))?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut buf)
        .with_context(|| format!("{}: bad PNG data", path.display()))?;
    let want = if colour {
        (png::ColorType::Rgb, png::BitDepth::Eight)
    } else {
        (png::ColorType::Grayscale, png::BitDepth::Sixteen)
    };
    if (info.color_type, info.bit_depth) != want {
        bail!(
            "{}: {:?} {:?}, expected {:?} {:?}",
            path.display(),
            info.color_type,
            info.bit_depth,
            want.0,
            want.1
        );
    }
    buf.truncate(info.buffer_size());
    Ok((info.width, info.height, buf))
}

/// One RGB-D frame to track.
struct Frame {
    frame: u64,
    seq: u64,
    source_stamp_ns: u64,
    camera: PinholeCamera,
    rgb: Vec<u8>,
    depth: Vec<u16>,
    depth_scale: f64,
    /// Joint angles measured at the frame (from a recording), if any.
    joints: Option<Vec<f64>>,
}

/// The frames of an RGB-D folder.
fn folder_frames(input: &Path) -> anyhow::Result<Vec<Frame>> {
    let cam_path = input.join("camera.toml");
    let text = std::fs::read_to_string(&cam_path)
        .with_context(|| format!("reading {}", cam_path.display()))?;
    let c: CameraToml = toml::from_str(&text)
        .with_context(|| format!("{}: bad camera file", cam_path.display()))?;
    let camera = PinholeCamera::from_intrinsics(&glance_ipc::CameraIntrinsics {
        fx: c.fx,
        fy: c.fy,
        cx: c.cx,
        cy: c.cy,
        width: c.width,
        height: c.height,
    });
    camera
        .validate()
        .with_context(|| format!("{}", cam_path.display()))?;
    let index = input.join("frames.csv");
    let mut rows =
        csv::Reader::from_path(&index).with_context(|| format!("reading {}", index.display()))?;
    let mut frames = Vec::new();
    for (line, row) in rows.deserialize::<FrameRow>().enumerate() {
        let row = row.with_context(|| format!("{}: row {}", index.display(), line + 2))?;
        let (w, h, rgb) = read_png(&input.join(&row.color), true)?;
        let (dw, dh, depth_be) = read_png(&input.join(&row.depth), false)?;
        if (w, h) != (c.width, c.height) || (dw, dh) != (c.width, c.height) {
            bail!(
                "frame {}: images are {w}×{h} and {dw}×{dh}, camera.toml says {}×{}",
                row.frame,
                c.width,
                c.height
            );
        }
        frames.push(Frame {
            frame: row.frame,
            seq: row.seq,
            source_stamp_ns: row.source_stamp_ns,
            camera,
            rgb,
            depth: depth_be
                .chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]))
                .collect(),
            depth_scale: c.depth_scale,
            joints: None,
        });
    }
    Ok(frames)
}

/// The camera frames of a recording, each with the recorded joint state nearest in time.
fn recording_frames(input: &Path, dof: usize) -> anyhow::Result<Vec<Frame>> {
    use glance::recording::{Message, RecordingReader};
    let reader = RecordingReader::open(input)?;
    let mut joints: Vec<(u64, Vec<f64>)> = Vec::new();
    let mut frames = Vec::new();
    for m in reader.messages() {
        match m?.message {
            Message::Joints(j) if j.n as usize == dof => {
                joints.push((j.header.source_stamp_ns, j.position[..dof].to_vec()));
            }
            Message::Rgbd(f) => {
                let k = f.intrinsics;
                let camera = PinholeCamera::from_intrinsics(&k);
                camera
                    .validate()
                    .with_context(|| format!("{}: frame {}", input.display(), f.header.seq))?;
                let n = (k.width * k.height) as usize;
                frames.push(Frame {
                    frame: frames.len() as u64,
                    seq: f.header.seq,
                    source_stamp_ns: f.header.source_stamp_ns,
                    camera,
                    rgb: f.rgb[..3 * n].to_vec(),
                    depth: f.depth[..n].to_vec(),
                    depth_scale: f.depth_scale,
                    joints: None,
                });
            }
            _ => {}
        }
    }
    if frames.is_empty() {
        bail!(
            "{}: no camera frames (record with the rgbd stream)",
            input.display()
        );
    }
    joints.sort_by_key(|j| j.0);
    for f in &mut frames {
        let i = joints.partition_point(|j| j.0 < f.source_stamp_ns);
        let nearest = [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|i| joints.get(i))
            .min_by_key(|j| j.0.abs_diff(f.source_stamp_ns));
        f.joints = nearest.map(|j| j.1.clone());
    }
    Ok(frames)
}

/// Runs `glance vvs track`.
pub fn run(args: &TrackArgs) -> anyhow::Result<()> {
    let robot = args.robot.load()?;
    let q = args.robot.joints_for(&robot)?;
    let [ex, ey, ez] = args.eye[..] else {
        bail!("--eye takes x,y,z")
    };
    let [tx, ty, tz] = args.target[..] else {
        bail!("--target takes x,y,z")
    };
    let mut pose = look_at(DVec3::new(ex, ey, ez), DVec3::new(tx, ty, tz))?;
    let mut scene = RenderScene::from_robot(&robot);
    if args.simplify_mm > 0.0 {
        scene = scene.simplified(args.simplify_mm * 1e-3).0;
    }
    let params = ServoParams {
        max_iterations: args.max_iterations,
        surface_points: if args.no_depth { 0 } else { 400 },
        depth_match: args.depth_match,
        estimate_joints: args.estimate_joints,
        ..ServoParams::default()
    };
    let is_recording = args.input.extension().is_some_and(|e| e == "mcap");
    let frames = if is_recording {
        recording_frames(&args.input, robot.dof())?
    } else {
        folder_frames(&args.input)?
    };
    let database = match &args.keypoints {
        Some(p) => Some(KeypointDatabase::load_for(p, &robot)?),
        None => None,
    };
    let mut tracker: Option<Tracker> = None;
    let mut out = Vec::new();
    let mut lost = true;
    for f in frames {
        let t = match &mut tracker {
            Some(t) if *t.camera() == f.camera => t,
            _ => {
                let mut t = Tracker::new(robot.clone(), scene.clone(), f.camera, params);
                if let Some(db) = &database {
                    t.set_keypoints(db.clone(), KeypointParams::default())?;
                }
                tracker.insert(t)
            }
        };
        t.set_image(TrackerInput {
            rgb: &f.rgb,
            depth: &f.depth,
            depth_scale: f.depth_scale as f32,
        })?;
        let joints = f.joints.as_deref().unwrap_or(&q[..]);
        let est = if lost && t.has_keypoints() {
            let mut e = glance::vvs::Estimate::with_joints(joints.len());
            t.estimate_from_guess(pose, joints, &mut e)?;
            e
        } else {
            t.estimate(pose, joints)?
        };
        // Each frame starts from the last estimate, unless it was lost.
        lost = !est.converged;
        if est.converged {
            pose = est.camera_from_base;
        }
        let (_, r, p) = est
            .camera_from_base
            .inverse()
            .to_scale_rotation_translation();
        let r: DQuat = r;
        tracing::info!(
            frame = f.frame,
            converged = est.converged,
            iterations = est.iterations,
            residual_px = est.residual_px,
            "tracked"
        );
        out.push(PoseRow {
            frame: f.frame,
            seq: f.seq,
            source_stamp_ns: f.source_stamp_ns,
            x: p.x,
            y: p.y,
            z: p.z,
            qx: r.x,
            qy: r.y,
            qz: r.z,
            qw: r.w,
            residual_px: est.residual_px,
            iterations: est.iterations,
            converged: est.converged,
            inlier_ratio: est.inlier_ratio,
            edge_matches: est.matches.0,
            depth_matches: est.matches.1,
        });
    }
    let mut w = csv::Writer::from_path(&args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    for r in &out {
        w.serialize(r)?;
    }
    w.flush()?;
    let json = args.out.with_extension("json");
    let mut f =
        std::fs::File::create(&json).with_context(|| format!("writing {}", json.display()))?;
    serde_json::to_writer_pretty(&mut f, &out)?;
    f.write_all(b"\n")?;
    let ok = out.iter().filter(|r| r.converged).count();
    println!(
        "tracked {} frames ({ok} converged): {} and {}",
        out.len(),
        args.out.display(),
        json.display()
    );
    Ok(())
}
