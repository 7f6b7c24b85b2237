//! Placeholder until marching cubes lands.
use glam::DVec3;

/// Regular scalar grid, value at node (i,j,k) = values[i + nx*(j + ny*k)], node position
/// origin + spacing*(i,j,k).
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarGrid {
    /// Position of node (0,0,0).
    pub origin: DVec3,
    /// Node spacing.
    pub spacing: f64,
    /// Nodes along x, y, z.
    pub dims: [usize; 3],
    /// Values, x fastest.
    pub values: Vec<f64>,
}
