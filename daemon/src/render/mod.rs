//! CPU renderer for virtual visual servoing (paper C, Section III-A): the robot's meshes at
//! their link poses rasterised into a silhouette I_s, metric depth D_s and link index T_s,
//! plus an edge map from depth and link-index discontinuities.
//!
//! An edge-function rasteriser: fixed-point vertices (1/256 px), top-left fill rule so
//! shared edges are covered exactly once, back faces culled (a closed mesh's triangles grouped
//! eight at a time by normal and place, so that whole groups facing away are skipped before
//! any vertex of theirs is read), triangles clipped at the near
//! plane, a reciprocal-depth buffer interpolated affinely in screen space (exact for
//! perspective), all buffers allocated once. The hot loops have AVX2 kernels, chosen at run
//! time, that give the scalar path's results to the bit.

mod camera;
mod raster;
mod scene;
mod shade;
mod target;

pub use camera::{CameraError, PinholeCamera, look_at};
pub use raster::{RasterStats, Rasterizer};
pub use scene::{Part, RenderScene};
pub use shade::lambert_shade;
pub use target::RenderTarget;
