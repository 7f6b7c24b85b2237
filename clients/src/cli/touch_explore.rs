//! `glance touch explore`: the simulated hand explores one object by touch, driven over
//! iceoryx2 by `glance-touchd` (spawned, or a running one with `--attach`). Writes the final
//! model (PLY with variances, OBJ), the contact points, a picture like paper A's Fig. 2 and
//! a per-touch table.

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use glam::DVec3;
use glance::touch::export::{read_ply, write_obj, write_points_csv};
use glance::touch::metrics::{ChamferTarget, sample_surface_above_table};
use glance::touch::planner::Strategy;
use glance_ipc::{ShapeSummary, TouchAction, TouchActionStatus};
use glance_sim::touch::objects::{PAPER_OBJECTS, TouchObjectShape, paper_object};
use glance_sim::touch::world::{SceneLayout, TouchWorld};

use super::procs::{ChildGuard, sibling};
use super::touch_session::TouchSession;
use crate::attach::Glance;

/// `glance touch explore`.
#[derive(clap::Args, Debug)]
pub struct ExploreArgs {
    /// One of the paper's ten objects (cyl-1…4, box-1…3, spray-1…3).
    #[arg(long, conflicts_with = "mesh")]
    pub object: Option<String>,
    /// Any closed OBJ or STL mesh (metres, or see --mesh-scale), placed on the table.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Scale applied to --mesh (e.g. 0.001 for millimetres).
    #[arg(long, default_value_t = 1.0)]
    pub mesh_scale: f32,
    /// Touches to execute.
    #[arg(long, default_value_t = 12)]
    pub touches: usize,
    /// Touch selection: ordered (maximum variance), random or exhaustive.
    #[arg(long, default_value = "ordered")]
    pub strategy: Strategy,
    /// Seed of the simulator and of the random strategy.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The object does not move when touched.
    #[arg(long)]
    pub no_shift: bool,
    /// Use a running glance-touchd instead of starting one (it must write snapshots:
    /// `--snapshot-dir OUT/snapshot`, OUT being this command's --out).
    #[arg(long)]
    pub attach: bool,
    /// Reference library for category scores (from `glance experiment touch`).
    #[arg(long)]
    pub references: Option<PathBuf>,
    /// Longest wait for one model update, s.
    #[arg(long, default_value_t = 60.0)]
    pub timeout_s: f64,
    /// Output folder.
    #[arg(long, default_value = "touch-explore")]
    pub out: PathBuf,
}

fn object_shape(args: &ExploreArgs) -> anyhow::Result<TouchObjectShape> {
    match (&args.object, &args.mesh) {
        (Some(name), None) => paper_object(name).with_context(|| {
            format!("unknown object {name:?}; the paper's objects are {PAPER_OBJECTS:?}")
        }),
        (None, Some(path)) => {
            let mesh = glance::model::load_mesh(path, glam::Vec3::splat(args.mesh_scale), "object")
                .with_context(|| format!("reading {}", path.display()))?;
            let name = path
                .file_stem()
                .map_or("mesh".into(), |s| s.to_string_lossy().to_string());
            TouchObjectShape::from_mesh(&name, mesh)
                .with_context(|| format!("{} as a touch object", path.display()))
        }
        _ => bail!("give --object NAME or --mesh PATH"),
    }
}

/// Runs the command.
pub fn run(prefix: &str, args: &ExploreArgs) -> anyhow::Result<()> {
    let shape = object_shape(args)?;
    let truth_name = shape.name().to_string();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let snapshot = args.out.join("snapshot");
    let _ = std::fs::remove_dir_all(&snapshot);
    let mut world = TouchWorld::new(shape, SceneLayout::default(), args.seed);
    if args.no_shift {
        world = world.without_shift();
    }
    let mut daemon = if args.attach {
        None
    } else {
        let exe = sibling("glance-touchd")?;
        let mut a = vec![
            "--prefix".to_string(),
            prefix.to_string(),
            "--strategy".into(),
            format!("{:?}", args.strategy).to_lowercase(),
            "--seed".into(),
            args.seed.to_string(),
            "--snapshot-dir".into(),
            snapshot.display().to_string(),
        ];
        if let Some(r) = &args.references {
            a.push("--references".into());
            a.push(r.display().to_string());
        }
        Some(ChildGuard::spawn("glance-touchd", &exe, &a, false)?)
    };
    let glance = Glance::attach(prefix)?;
    let timeout = Duration::from_secs_f64(args.timeout_s.max(0.1));
    let mut session = TouchSession::start(&glance, prefix, world, timeout, &mut daemon)?;
    let eye = session.world.eye();
    eprintln!("{truth_name}: first model from the first view");
    // The true surface where the object stood for the first view (the model's frame).
    let truth = {
        let m = session.world.object.world_mesh();
        let v: Vec<DVec3> = m.positions.iter().map(|p| p.as_dvec3()).collect();
        ChamferTarget::new(sample_surface_above_table(&v, &m.triangles, 0.003))
    };
    let mut table = std::fs::File::create(args.out.join("touches.csv"))?;
    writeln!(
        table,
        "touch,action,angle_deg,height_m,cells,max_variance,chamfer_mm,best_category,model_version"
    )?;
    let mut measured: Vec<DVec3> = Vec::new();
    // Chamfer distance of the model above the table (the object cannot be below it), mm.
    let chamfer_now = || -> f64 {
        match read_ply(&snapshot.join("model.ply")) {
            Ok((m, _)) => {
                let pts = sample_surface_above_table(&m.vertices, &m.triangles, 0.003);
                truth.distance(&pts) * 1e3
            }
            Err(_) => f64::NAN,
        }
    };
    let row = |t: usize, a: &TouchAction, cells: usize, s: &Option<ShapeSummary>, c: f64| {
        format!(
            "{t},{},{:.1},{:.3},{cells},{:.3},{c:.2},{},{}",
            a.action_index,
            a.angle.to_degrees(),
            a.height,
            s.map_or(f64::NAN, |s| s.max_variance),
            s.map_or(-1, |s| s.best_category as i64),
            a.model_version
        )
    };
    let c0 = chamfer_now();
    writeln!(table, "{}", row(0, &session.action, 0, &session.shape, c0))?;
    for t in 1..=args.touches {
        if session.action.status & TouchActionStatus::EXHAUSTED != 0 {
            eprintln!("every action has been tried after {} touches", t - 1);
            break;
        }
        let step = session.touch(&mut daemon)?;
        measured.extend(&step.contacts);
        let c = chamfer_now();
        let s = session.shape;
        eprintln!(
            "touch {t}/{}: action {} ({:.1}°, {:.3} m), {} cells; max variance {:.4}, Chamfer {c:.1} mm",
            args.touches,
            step.action.action_index,
            step.action.angle.to_degrees(),
            step.action.height,
            step.cells,
            s.map_or(f64::NAN, |s| s.max_variance),
        );
        writeln!(table, "{}", row(t, &step.action, step.cells, &s, c))?;
    }
    let shape = session.shape;
    if let Some(d) = daemon.as_mut() {
        d.stop(Duration::from_secs(5));
    }
    let (mesh, var) = read_ply(&snapshot.join("model.ply")).map_err(anyhow::Error::msg)?;
    std::fs::copy(snapshot.join("model.ply"), args.out.join("model.ply"))?;
    write_obj(&args.out.join("model.obj"), &mesh)?;
    write_points_csv(&args.out.join("contacts_world.csv"), &measured)?;
    std::fs::copy(
        snapshot.join("tactile.csv"),
        args.out.join("contacts_model.csv"),
    )?;
    let read_points = |p: PathBuf| -> anyhow::Result<Vec<DVec3>> {
        let mut r =
            csv::Reader::from_path(&p).with_context(|| format!("reading {}", p.display()))?;
        r.deserialize::<(f64, f64, f64)>()
            .map(|x| {
                x.map(|(a, b, c)| DVec3::new(a, b, c))
                    .map_err(anyhow::Error::from)
            })
            .collect()
    };
    let visual = read_points(snapshot.join("visual.csv"))?;
    let tactile = read_points(snapshot.join("tactile.csv"))?;
    super::mesh_picture::write_model_picture(
        &args.out.join("model.png"),
        &mesh,
        &var,
        &visual,
        &tactile,
        eye,
    )?;
    if let Some(s) = shape {
        eprintln!(
            "model v{}: {} touches, {} training points, volume {:.0} cm³, max variance {:.4}",
            s.model_version,
            s.touches,
            s.training_points,
            s.volume * 1e6,
            s.max_variance
        );
    }
    if let (Some(path), Some(s)) = (&args.references, shape)
        && s.status & glance_ipc::ShapeStatus::NO_REFERENCES == 0
    {
        let lib = glance::touch::references::ReferenceLibrary::load(path)?;
        let scores: Vec<String> = lib
            .categories
            .iter()
            .zip(&s.category_scores)
            .map(|(c, v)| format!("{c} {v:.2}"))
            .collect();
        eprintln!(
            "category: {} ({})",
            lib.categories
                .get(s.best_category as usize)
                .map_or("?", |c| c.as_str()),
            scores.join(", ")
        );
    }
    eprintln!(
        "wrote model.ply, model.obj, model.png, contacts_*.csv, touches.csv in {}",
        args.out.display()
    );
    Ok(())
}
