//! `glance render`: the silhouette, a depth colour map and the link-index map of a robot side
//! by side, so a user can check a URDF and a camera set-up at a glance.

use std::path::PathBuf;

use anyhow::{Context, bail};
use glam::{DAffine3, DVec3};
use glance::model::RobotModel;
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget};
use plotters::prelude::*;

use super::plot::register_font;
use super::robot_args::RobotArgs;

/// Arguments of `glance render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The robot and its joints.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Intrinsics and size: fx,fy,cx,cy,width,height (default: Kinect 525,525,319.5,239.5,640,480).
    #[arg(long, value_delimiter = ',')]
    pub camera: Vec<f64>,
    /// Camera position in the robot base frame, m (default: framed automatically).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub eye: Vec<f64>,
    /// Point the camera looks at, m (default: the centre of the robot).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub target: Vec<f64>,
    /// PNG file to write.
    #[arg(long, short, default_value = "render.png")]
    pub out: PathBuf,
    /// Print the robot's joints and limits and exit.
    #[arg(long)]
    pub list_joints: bool,
}

fn vec3(v: &[f64], name: &str) -> anyhow::Result<DVec3> {
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        bail!("--{name} takes three finite values x,y,z");
    }
    Ok(DVec3::new(v[0], v[1], v[2]))
}

/// Camera pose looking from `eye` at `target`, z up in the world: camera x right, y down.
pub fn look_at(eye: DVec3, target: DVec3) -> anyhow::Result<DAffine3> {
    glance::render::look_at(eye, target).context("--eye and --target coincide")
}

/// A perceptually ordered colour for t ∈ [0, 1] (near = warm, far = cool).
fn depth_colour(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (0.0, (180, 4, 38)),
        (0.35, (244, 154, 123)),
        (0.5, (221, 221, 221)),
        (0.65, (141, 176, 254)),
        (1.0, (59, 76, 192)),
    ];
    let i = stops
        .iter()
        .rposition(|(s, _)| *s <= t)
        .unwrap_or(0)
        .min(stops.len() - 2);
    let ((s0, c0), (s1, c1)) = (stops[i], stops[i + 1]);
    let u = (t - s0) / (s1 - s0);
    let lerp = |a: u8, b: u8| (a as f64 + u * (b as f64 - a as f64)).round() as u8;
    RGBColor(lerp(c0.0, c1.0), lerp(c0.1, c1.1), lerp(c0.2, c1.2))
}

fn link_colour(l: usize) -> RGBColor {
    // Golden-angle hues: neighbouring links get distinct colours.
    let h = (l as f64 * 137.508) % 360.0;
    let (s, v) = (0.65, 0.95);
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    RGBColor(
        ((r + m) * 255.0) as u8,
        ((g + m) * 255.0) as u8,
        ((b + m) * 255.0) as u8,
    )
}

/// Runs `glance render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let robot = args.robot.load()?;
    if args.list_joints {
        for j in robot.movable_joints() {
            let lim = j
                .limits
                .map_or("unlimited".to_string(), |(lo, hi)| format!("[{lo}, {hi}]"));
            println!(
                "{:3}  {:<28} {:?} {lim}",
                j.dof.unwrap_or(0),
                j.name,
                j.kind
            );
        }
        return Ok(());
    }
    let q = args.robot.joints_for(&robot)?;
    let camera = match args.camera.as_slice() {
        [] => PinholeCamera::kinect_640x480(),
        [fx, fy, cx, cy, w, h] => PinholeCamera {
            fx: *fx as f32,
            fy: *fy as f32,
            cx: *cx as f32,
            cy: *cy as f32,
            width: *w as u32,
            height: *h as u32,
            ..PinholeCamera::kinect_640x480()
        },
        _ => bail!("--camera takes six values fx,fy,cx,cy,width,height"),
    };
    camera.validate()?;
    let scene = RenderScene::from_robot(&robot);
    let poses = robot.forward_kinematics(&q);
    let (lo, hi) = scene
        .bounds(&poses)
        .context("the robot has no visual geometry")?;
    let centre = ((lo + hi) * 0.5).as_dvec3();
    let target = if args.target.is_empty() {
        centre
    } else {
        vec3(&args.target, "target")?
    };
    let eye = if args.eye.is_empty() {
        let size = (hi - lo).as_dvec3().length().max(0.1);
        let focal =
            (camera.fx as f64 / camera.width as f64).max(camera.fy as f64 / camera.height as f64);
        target + DVec3::new(1.0, 0.5, 0.35).normalize() * (1.25 * size * focal)
    } else {
        vec3(&args.eye, "eye")?
    };
    let view = look_at(eye, target)?;
    let mut t = RenderTarget::new(&camera);
    Rasterizer::new(&scene).render(&scene, &poses, &view, &camera, &mut t);
    t.compute_edges(0.02);
    write_png(&args.out, &t, &robot)?;
    let covered = t.coverage();
    println!(
        "{}: {} links, {} triangles, {} of {} pixels covered ({:.1} %); wrote {}",
        robot.name,
        robot.links.len(),
        scene.triangle_count(),
        covered,
        camera.width * camera.height,
        100.0 * covered as f64 / (camera.width * camera.height) as f64,
        args.out.display()
    );
    Ok(())
}

fn write_png(path: &std::path::Path, t: &RenderTarget, robot: &RobotModel) -> anyhow::Result<()> {
    register_font();
    let (w, h) = (t.width, t.height);
    let title = 28;
    let root = BitMapBackend::new(path, (3 * w, h + title)).into_drawing_area();
    root.fill(&BLACK)?;
    let depths: Vec<f32> = t
        .inv_depth
        .iter()
        .filter(|d| **d > 0.0)
        .map(|d| 1.0 / d)
        .collect();
    let (dmin, dmax) = depths
        .iter()
        .fold((f32::INFINITY, 0.0f32), |(a, b), d| (a.min(*d), b.max(*d)));
    for v in 0..h {
        for u in 0..w {
            let y = (v + title) as i32;
            if t.silhouette(u, v) {
                let edge = t.edges[(v * w + u) as usize] != 0;
                root.draw_pixel(
                    (u as i32, y),
                    &if edge { RGBColor(255, 200, 0) } else { WHITE },
                )?;
                let d = t.depth(u, v).unwrap_or(dmax);
                let s = if dmax > dmin {
                    ((d - dmin) / (dmax - dmin)) as f64
                } else {
                    0.5
                };
                root.draw_pixel(((w + u) as i32, y), &depth_colour(s))?;
                root.draw_pixel(
                    ((2 * w + u) as i32, y),
                    &link_colour(t.link_at(u, v).unwrap_or(0)),
                )?;
            }
        }
    }
    let style = ("sans-serif", 18).into_font().color(&WHITE);
    root.draw_text("silhouette I_s (edges in yellow)", &style, (8, 5))?;
    root.draw_text(
        &format!("depth D_s: {dmin:.2} m (red) … {dmax:.2} m (blue)"),
        &style,
        (w as i32 + 8, 5),
    )?;
    root.draw_text(
        &format!(
            "link index T_s ({} links of {})",
            robot.links.len(),
            robot.name
        ),
        &style,
        (2 * w as i32 + 8, 5),
    )?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
