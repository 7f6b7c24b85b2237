//! `glance camera snapshot`: RGB-D frames from the camera service written as the RGB-D folder
//! format — `frame_NNNNNN_color.png` (8-bit RGB), `frame_NNNNNN_depth.png` (16-bit grey,
//! depth in units of `depth_scale` metres, 0 = no depth) and `camera.toml` (intrinsics and
//! depth scale), with the frames' stamps in `frames.csv`.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use glance_ipc::RgbdFrame;
use glance_ipc::qos::Qos;

use crate::Glance;

/// Arguments of `glance camera snapshot`.
#[derive(clap::Args, Debug)]
pub struct SnapshotArgs {
    /// Output folder (created).
    #[arg(long, default_value = "rgbd")]
    pub out: PathBuf,
    /// Frames to write.
    #[arg(long, short = 'n', default_value_t = 1)]
    pub count: usize,
    /// Give up when no frame arrives for this many seconds.
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
}

/// `glance camera …`.
#[derive(clap::Subcommand, Debug)]
pub enum CameraCommand {
    /// Write RGB-D frames from the camera service to a folder (colour PNG, 16-bit depth PNG,
    /// camera.toml).
    Snapshot(SnapshotArgs),
}

/// Writes an 8- or 16-bit PNG.
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> anyhow::Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut enc = png::Encoder::new(BufWriter::new(file), width, height);
    enc.set_color(colour);
    enc.set_depth(depth);
    enc.write_header()?
        .write_image_data(data)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// One frame's images and the facts `camera.toml` and `frames.csv` need.
struct Copied {
    seq: u64,
    stamp_ns: u64,
    intrinsics: glance_ipc::CameraIntrinsics,
    depth_scale: f64,
    rgb: Vec<u8>,
    depth_be: Vec<u8>,
}

fn copy(f: &RgbdFrame) -> Copied {
    let n = (f.intrinsics.width * f.intrinsics.height) as usize;
    Copied {
        seq: f.header.seq,
        stamp_ns: f.header.source_stamp_ns,
        intrinsics: f.intrinsics,
        depth_scale: f.depth_scale,
        rgb: f.rgb[..3 * n].to_vec(),
        // PNG stores 16-bit samples big-endian.
        depth_be: f.depth[..n].iter().flat_map(|d| d.to_be_bytes()).collect(),
    }
}

/// Runs `glance camera snapshot`.
pub fn snapshot(prefix: &str, args: &SnapshotArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let glance = Glance::attach(prefix)?;
    let mut frames = glance.subscribe_with::<RgbdFrame>(glance.names().rgbd(), Qos::IMAGE)?;
    let mut index = BufWriter::new(std::fs::File::create(args.out.join("frames.csv"))?);
    writeln!(index, "frame,seq,source_stamp_ns,color,depth")?;
    let mut camera_written = false;
    for i in 0..args.count {
        let c = frames
            .next_with(Duration::from_secs_f64(args.timeout), copy)?
            .with_context(|| {
                format!(
                    "no RGB-D frame on {} within {:.1} s: is glance-sim running with --camera?",
                    frames.service(),
                    args.timeout
                )
            })?;
        let k = c.intrinsics;
        if !camera_written {
            let toml = format!(
                "# glance RGB-D folder: intrinsics in pixels; depth PNG values × depth_scale = metres\nfx = {}\nfy = {}\ncx = {}\ncy = {}\nwidth = {}\nheight = {}\ndepth_scale = {}\n",
                k.fx, k.fy, k.cx, k.cy, k.width, k.height, c.depth_scale
            );
            std::fs::write(args.out.join("camera.toml"), toml)?;
            camera_written = true;
        }
        let (colour, depth) = (
            format!("frame_{i:06}_color.png"),
            format!("frame_{i:06}_depth.png"),
        );
        write_png(
            &args.out.join(&colour),
            k.width,
            k.height,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &c.rgb,
        )?;
        write_png(
            &args.out.join(&depth),
            k.width,
            k.height,
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
            &c.depth_be,
        )?;
        writeln!(index, "{i},{},{},{colour},{depth}", c.seq, c.stamp_ns)?;
    }
    index.flush()?;
    println!("wrote {} frames to {}", args.count, args.out.display());
    Ok(())
}
