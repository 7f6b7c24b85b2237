use crate::model::TriMesh;

/// Lanes of one batch: the vector width of the AVX2 triangle pass.
pub(crate) const LANES: usize = 8;

/// A mesh's triangles regrouped for the vector pass, eight at a time: per batch, the first,
/// second and third corners of its triangles as indices into the screen-vertex array, each
/// times four (a screen vertex is four 32-bit words, so a gather reads a field at
/// `index·4 + field`). The last batch is padded with vertex 0 and masked by [`Self::count`].
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct TriangleBatches {
    pub(crate) batches: Vec<[[i32; LANES]; 3]>,
    /// The vertex positions eight at a time, x, y and z apart (the last batch padded with
    /// the first vertex), for the vector vertex transform.
    pub(crate) positions: Vec<[[f32; LANES]; 3]>,
    /// Triangles held.
    pub(crate) count: usize,
    /// One more than the largest vertex index, so that rendering can check, in constant
    /// time, that every gather stays inside the mesh's screen vertices.
    pub(crate) vertices_needed: usize,
}

impl TriangleBatches {
    /// The batches of `mesh`, or `None` when its indices do not fit the 32-bit gathers (a mesh
    /// of more than 2^29 vertices, drawn by the scalar path instead).
    pub(crate) fn new(mesh: &TriMesh) -> Option<Self> {
        let mut vertices_needed = 0usize;
        let mut batches = Vec::with_capacity(mesh.triangles.len().div_ceil(LANES));
        for chunk in mesh.triangles.chunks(LANES) {
            let mut b = [[0i32; LANES]; 3];
            for (lane, t) in chunk.iter().enumerate() {
                for (corner, &i) in t.iter().enumerate() {
                    vertices_needed = vertices_needed.max(i as usize + 1);
                    b[corner][lane] = i32::try_from(i).ok()?.checked_mul(4)?;
                }
            }
            batches.push(b);
        }
        let positions = mesh
            .positions
            .chunks(LANES)
            .map(|chunk| {
                let mut b = [
                    [chunk[0].x; LANES],
                    [chunk[0].y; LANES],
                    [chunk[0].z; LANES],
                ];
                for (lane, p) in chunk.iter().enumerate() {
                    (b[0][lane], b[1][lane], b[2][lane]) = (p.x, p.y, p.z);
                }
                b
            })
            .collect();
        Some(Self {
            batches,
            positions,
            count: mesh.triangles.len(),
            vertices_needed,
        })
    }

    /// Whether these batches can stand for `mesh` (same triangle count, every index inside
    /// its vertices). A mesh edited after its scene was built with the same counts would be
    /// drawn from the stale batches: meshes are not meant to change once in a scene.
    pub(crate) fn fits(&self, mesh: &TriMesh) -> bool {
        self.count == mesh.triangles.len()
            && self.vertices_needed <= mesh.positions.len()
            && self.positions.len() == mesh.positions.len().div_ceil(LANES)
    }
}
