//! `glance bench render`: the render budget check. Virtual visual servoing renders the model
//! 10–30 times per 30 Hz camera frame, so one render must take at most 1 ms (paper C, Section
//! III-A). This measures the median frame time on the robot (and camera) given and, with
//! `--check`, fails when it exceeds the budget.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use glam::DVec3;
use glance::model::{DEFAULT_VISIBILITY_DIRECTIONS, embedded_robot, load_urdf};
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget};

use super::render::look_at;

/// Arguments of `glance bench render`.
#[derive(clap::Args, Debug)]
pub struct BenchRenderArgs {
    /// Robot description (default: the embedded robot).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Frames to time.
    #[arg(long, default_value_t = 300)]
    pub frames: usize,
    /// Exit with status 1 when the median frame time exceeds `--budget-ms`.
    #[arg(long)]
    pub check: bool,
    /// The budget, ms.
    #[arg(long, default_value_t = 1.0)]
    pub budget_ms: f64,
    /// Render the lighter tracking mesh, simplified to within this many millimetres of the
    /// full one, instead of the full mesh.
    #[arg(long, value_name = "MM")]
    pub simplify: Option<f32>,
    /// Image width and height.
    #[arg(long, value_delimiter = ',', default_value = "640,480")]
    pub size: Vec<u32>,
    /// Time the scalar path, with the AVX2 kernels turned off (what a CPU without AVX2 runs).
    #[arg(long)]
    pub scalar: bool,
    /// Test every triangle alone instead of first skipping the batches of eight that face
    /// wholly away from the camera (the same frame, for comparison).
    #[arg(long)]
    pub no_batch_skip: bool,
    /// Draw every triangle, also those that no camera outside the robot's parts can see
    /// (by default they are found by ray sampling when the scene is built, and dropped; the
    /// picture is the same).
    #[arg(long)]
    pub all_triangles: bool,
}

/// Runs `glance bench render`.
pub fn run(args: &BenchRenderArgs) -> anyhow::Result<()> {
    let robot = match &args.urdf {
        Some(p) => load_urdf(p, &[])?,
        None => embedded_robot(),
    };
    let [w, h] = args.size[..] else {
        bail!("--size takes width,height")
    };
    let camera = PinholeCamera::kinect_640x480().scaled(w, h);
    camera.validate()?;
    let mut scene = RenderScene::from_robot(&robot);
    if let Some(mm) = args.simplify {
        let full = scene.triangle_count();
        let (s, err) = scene.simplified(mm * 1e-3);
        println!(
            "tracking mesh: {full} → {} triangles, within {:.3} mm of the full mesh",
            s.triangle_count(),
            err * 1e3
        );
        scene = s;
    }
    if !args.all_triangles {
        let started = Instant::now();
        let (pruned, dropped) = scene.without_hidden(DEFAULT_VISIBILITY_DIRECTIONS);
        println!(
            "hidden triangles: {dropped} of {} dropped (no camera outside the parts sees them; \
             {:.1} s to find)",
            scene.triangle_count(),
            started.elapsed().as_secs_f64()
        );
        scene = pruned;
    }
    let q = robot.home();
    let poses = robot.forward_kinematics(&q);
    let (lo, hi) = scene
        .bounds(&poses)
        .ok_or_else(|| anyhow::anyhow!("no visual geometry"))?;
    let (centre, size) = (((lo + hi) * 0.5).as_dvec3(), (hi - lo).as_dvec3().length());
    // Framed so the robot fills a good part of the image, as in tracking (the Panda 15.5 %,
    // in the renderer issue's 15–30 %).
    let view = look_at(
        centre + DVec3::new(1.0, 0.5, 0.35).normalize() * (0.7 * size),
        centre,
    )?;
    let mut r = Rasterizer::new(&scene);
    r.set_vector(!args.scalar);
    r.set_batch_skipping(!args.no_batch_skip);
    println!(
        "kernels: {}",
        if r.vector() {
            "AVX2"
        } else if args.scalar {
            "scalar (--scalar)"
        } else {
            "scalar (this CPU has no AVX2)"
        }
    );
    let mut t = RenderTarget::new(&camera);
    for _ in 0..10 {
        r.render(&scene, &poses, &view, &camera, &mut t);
    }
    let mut times: Vec<f64> = (0..args.frames.max(1))
        .map(|_| {
            let s = Instant::now();
            r.render(&scene, &poses, &view, &camera, &mut t);
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let p99 = times[(times.len() * 99 / 100).min(times.len() - 1)];
    let fill = 100.0 * t.coverage() as f64 / (w * h) as f64;
    println!(
        "{}: {} triangles, {w}×{h}, {fill:.1} % covered: median {median:.3} ms ({:.0} frames/s), min {:.3} ms, p99 {p99:.3} ms; budget {:.3} ms: {}",
        robot.name,
        scene.triangle_count(),
        1e3 / median,
        times[0],
        args.budget_ms,
        if median <= args.budget_ms {
            "met"
        } else {
            "EXCEEDED"
        }
    );
    let st = r.stats;
    println!(
        "  per frame: {} triangles: {} outside, {} back faces ({} batches of eight skipped whole), {} with no pixel centre, {} near-clipped, {} scanned; {} fragments",
        st.triangles,
        st.outside,
        st.back_faces,
        st.back_facing_batches,
        st.no_centre,
        st.near_clipped,
        st.scanned,
        st.fragments
    );
    if args.check && median > args.budget_ms {
        std::process::exit(1);
    }
    Ok(())
}
