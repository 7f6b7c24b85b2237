use glam::{DVec3, Vec3};

use crate::model::TriMesh;

/// Lanes of one batch: the vector width of the AVX2 triangle pass.
pub(crate) const LANES: usize = 8;

/// Cells per side of the octahedral map of normal directions that groups a closed mesh's
/// triangles (8×8 cells of about 20° each): a batch drawn from one cell has a narrow normal
/// cone, so the whole batch faces away from the camera about as often as a single triangle.
const NORMAL_CELLS: u32 = 8;

/// Extra angle (sine) a batch must face away by before it is skipped whole: the per-triangle
/// test works on vertices rounded to 1/256 px, and a triangle seen almost edge-on can round
/// either way. (Such a triangle lies on a closed mesh's rim, where front faces cover it.)
const FACING_MARGIN: f64 = 0.01;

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
    /// Per batch, the cone of its triangles' normals, for skipping batches that face wholly
    /// away from the camera, stored eight batches at a time field by field (the vector pass
    /// tests eight at once, the scalar path one lane); empty for meshes drawn double-sided.
    pub(crate) cone_lanes: Vec<ConeLanes>,
    /// Triangles held.
    pub(crate) count: usize,
    /// One more than the largest vertex index, so that rendering can check, in constant
    /// time, that every gather stays inside the mesh's screen vertices.
    pub(crate) vertices_needed: usize,
}

impl TriangleBatches {
    /// The batches of `mesh`, or `None` when its indices do not fit the 32-bit gathers (a mesh
    /// of more than 2^29 vertices, drawn by the scalar path instead). With `cull` (a closed
    /// mesh whose back faces are culled) the triangles are regrouped in [`coherent_order`] and
    /// each batch gets its normal cone; the mesh itself keeps its order (a tracking mesh is
    /// simplified from it, and meshoptimizer's result depends on the order).
    pub(crate) fn new(mesh: &TriMesh, cull: bool) -> Option<Self> {
        if cull {
            Self::in_order(mesh, &coherent_order(mesh), true)
        } else {
            Self::in_order(mesh, &mesh.triangles, false)
        }
    }

    /// The batches of `triangles` (those of `mesh`, in any order).
    fn in_order(mesh: &TriMesh, triangles: &[[u32; 3]], cull: bool) -> Option<Self> {
        let mut vertices_needed = 0usize;
        let mut batches = Vec::with_capacity(triangles.len().div_ceil(LANES));
        for chunk in triangles.chunks(LANES) {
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
        let cones: Vec<NormalCone> = if cull {
            triangles
                .chunks(LANES)
                .map(|chunk| NormalCone::of(&mesh.positions, chunk))
                .collect()
        } else {
            Vec::new()
        };
        let cone_lanes = cones.chunks(LANES).map(ConeLanes::of).collect();
        Some(Self {
            batches,
            positions,
            cone_lanes,
            count: triangles.len(),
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
            && (self.cone_lanes.is_empty()
                || self.cone_lanes.len() == self.batches.len().div_ceil(LANES))
    }

    /// Triangles in batch `k`.
    #[inline(always)]
    pub(crate) fn len_of(&self, k: usize) -> usize {
        (self.count - k * LANES).min(LANES)
    }

    /// Lane `lane` of batch `k` as a triangle of the mesh (its indices, undoing the ×4).
    #[inline(always)]
    pub(crate) fn triangle(&self, k: usize, lane: usize) -> [u32; 3] {
        let b = &self.batches[k];
        [0, 1, 2].map(|c| (b[c][lane] / 4) as u32)
    }

    /// Whether batch `k` faces wholly away from `eye` (the camera centre in the mesh frame),
    /// so that none of its triangles can be drawn. Always false for double-sided meshes and
    /// without an eye.
    #[inline(always)]
    pub(crate) fn faces_away(&self, k: usize, eye: Option<Vec3>) -> bool {
        eye.is_some_and(|e| {
            self.cone_lanes
                .get(k / LANES)
                .is_some_and(|c| c.lane(k % LANES).faces_away(e))
        })
    }
}

/// The normals of a batch's triangles and the ball holding its vertices: every triangle of
/// the batch faces away from an eye `e` when `(c − e)·a > |c − e|·sin α + r·(1 + sin α)`, for
/// the cone's axis `a` and half-angle `α` (margin included) and the ball's centre `c` and
/// radius `r`. (For any point p of the ball and normal n of the cone, the angle between
/// `p − e` and `a` is then under 90° − α, so `(p − e)·n > 0`: the eye is behind the plane.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NormalCone {
    center: Vec3,
    axis: Vec3,
    /// sin(α + margin); infinite when the normals spread over a hemisphere or more (never
    /// skipped).
    sin: f32,
    /// r·(1 + sin), rounded up.
    reach: f32,
}

impl NormalCone {
    /// The cone of `triangles` (indices into `positions`). Degenerate triangles, which no
    /// side draws, do not widen it.
    fn of(positions: &[Vec3], triangles: &[[u32; 3]]) -> Self {
        let corner = |i: u32| positions[i as usize].as_dvec3();
        let normals: Vec<DVec3> = triangles
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(corner);
                (b - a).cross(c - a).try_normalize()
            })
            .collect();
        let (lo, hi) = triangles
            .iter()
            .flatten()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &i| {
                (lo.min(corner(i)), hi.max(corner(i)))
            });
        let center = (lo + hi) * 0.5;
        let radius = triangles
            .iter()
            .flatten()
            .map(|&i| corner(i).distance(center))
            .fold(0.0, f64::max);
        let never = Self {
            center: center.as_vec3(),
            axis: Vec3::Z,
            sin: f32::INFINITY,
            reach: f32::INFINITY,
        };
        let Some(axis) = normals.iter().sum::<DVec3>().try_normalize() else {
            return never;
        };
        let cos = normals.iter().map(|n| n.dot(axis)).fold(1.0, f64::min);
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let margin_cos = (1.0 - FACING_MARGIN * FACING_MARGIN).sqrt();
        // sin(α + δ) and cos(α + δ): past 90° no eye sees every triangle from behind.
        let (sin, cos) = (
            sin * margin_cos + cos * FACING_MARGIN,
            cos * margin_cos - sin * FACING_MARGIN,
        );
        if cos <= 0.0 {
            return never;
        }
        Self {
            center: center.as_vec3(),
            axis: axis.as_vec3(),
            // Rounded outwards so that the f32 test stays on the safe side.
            sin: (sin * (1.0 + 1e-6)) as f32,
            reach: (radius * (1.0 + sin) * (1.0 + 1e-6) + 1e-7) as f32,
        }
    }

    /// Whether every triangle of the batch faces away from `eye`. (The vector pass tests
    /// eight cones at once with the same operations in the same order: `ConeLanes`.)
    #[inline(always)]
    fn faces_away(&self, eye: Vec3) -> bool {
        let d = self.center - eye;
        let dot = (d.x * self.axis.x + d.y * self.axis.y) + d.z * self.axis.z;
        let length = ((d.x * d.x + d.y * d.y) + d.z * d.z).sqrt();
        dot > length * self.sin + self.reach
    }
}

/// The normal cones of eight batches, field by field (a missing batch never faces away).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ConeLanes {
    /// Ball centres, x, y and z.
    pub(crate) center: [[f32; LANES]; 3],
    /// Cone axes, x, y and z.
    pub(crate) axis: [[f32; LANES]; 3],
    /// See [`NormalCone`].
    pub(crate) sin: [f32; LANES],
    /// See [`NormalCone`].
    pub(crate) reach: [f32; LANES],
}

impl ConeLanes {
    fn of(cones: &[NormalCone]) -> Self {
        let mut l = Self {
            center: [[0.0; LANES]; 3],
            axis: [[0.0; LANES]; 3],
            sin: [f32::INFINITY; LANES],
            reach: [f32::INFINITY; LANES],
        };
        for (k, c) in cones.iter().enumerate() {
            for a in 0..3 {
                l.center[a][k] = c.center[a];
                l.axis[a][k] = c.axis[a];
            }
            l.sin[k] = c.sin;
            l.reach[k] = c.reach;
        }
        l
    }

    /// The cone of the batch in lane `k`.
    #[inline(always)]
    fn lane(&self, k: usize) -> NormalCone {
        NormalCone {
            center: Vec3::new(self.center[0][k], self.center[1][k], self.center[2][k]),
            axis: Vec3::new(self.axis[0][k], self.axis[1][k], self.axis[2][k]),
            sin: self.sin[k],
            reach: self.reach[k],
        }
    }
}

/// A closed mesh's triangles reordered so that each run of eight (a batch) shares a narrow
/// normal cone and a small ball: sorted by a cell of the octahedral map of their normals,
/// then along a Morton curve of their centroids. Drawing order does not change a frame: the
/// depth test keeps the nearest fragment whatever the order, and a mesh has one link index.
pub(crate) fn coherent_order(mesh: &TriMesh) -> Vec<[u32; 3]> {
    let Some((lo, hi)) = mesh.bounds() else {
        return mesh.triangles.clone();
    };
    let extent = (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
    let key = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
        let cell = match (b - a).cross(c - a).try_normalize() {
            Some(n) => octahedral_cell(n),
            None => NORMAL_CELLS * NORMAL_CELLS, // degenerate: last, together
        };
        let centroid = ((a + b + c) / 3.0).as_vec3();
        let q = ((centroid - lo) / extent * 1023.0).clamp(Vec3::ZERO, Vec3::splat(1023.0));
        (cell, morton3(q.x as u32, q.y as u32, q.z as u32))
    };
    let mut keyed: Vec<((u32, u32), [u32; 3])> =
        mesh.triangles.iter().map(|t| (key(t), *t)).collect();
    keyed.sort_by_key(|&(k, _)| k);
    keyed.into_iter().map(|(_, t)| t).collect()
}

/// The cell of unit vector `n` in an octahedral map (the sphere unfolded onto a square) of
/// `NORMAL_CELLS` cells a side: cells of nearly equal solid angle, no singular pole.
fn octahedral_cell(n: DVec3) -> u32 {
    let p = n / (n.x.abs() + n.y.abs() + n.z.abs());
    let (u, v) = if p.z >= 0.0 {
        (p.x, p.y)
    } else {
        (
            (1.0 - p.y.abs()) * p.x.signum(),
            (1.0 - p.x.abs()) * p.y.signum(),
        )
    };
    let cell = |c: f64| (((c + 1.0) * 0.5 * NORMAL_CELLS as f64) as u32).min(NORMAL_CELLS - 1);
    cell(u) * NORMAL_CELLS + cell(v)
}

/// Interleaves the low 10 bits of three coordinates (a Morton code): nearby codes are nearby
/// points, mostly.
fn morton3(x: u32, y: u32, z: u32) -> u32 {
    let spread = |mut v: u32| {
        v &= 0x3ff;
        v = (v | (v << 16)) & 0x0300_00ff;
        v = (v | (v << 8)) & 0x0300_f00f;
        v = (v | (v << 4)) & 0x030c_30c3;
        (v | (v << 2)) & 0x0924_9249
    };
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng, rngs::SmallRng, seq::SliceRandom};

    use super::*;
    use crate::model::sphere_mesh;

    fn random_point(rng: &mut SmallRng, scale: f32) -> Vec3 {
        Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * scale
    }

    #[test]
    fn a_batch_said_to_face_away_has_every_corner_behind_its_plane() {
        let mut rng = SmallRng::seed_from_u64(3);
        let mut skipped = 0;
        for _ in 0..2000 {
            // A small patch of nearly parallel triangles somewhere, eyes all around it.
            let centre = random_point(&mut rng, 1.0);
            let normal = random_point(&mut rng, 1.0).normalize_or(Vec3::Z);
            let (u, v) = normal.any_orthonormal_pair();
            let spread = rng.random_range(0.0..0.6);
            let size = rng.random_range(0.001..0.2);
            let mut positions = Vec::new();
            let mut triangles = Vec::new();
            for _ in 0..LANES {
                let base = positions.len() as u32;
                let tilt = normal + random_point(&mut rng, spread);
                let (a, b) = tilt.normalize().any_orthonormal_pair();
                let at = centre
                    + (u * rng.random_range(-1.0..1.0) + v * rng.random_range(-1.0..1.0)) * size;
                positions.extend([at, at + a * size * 0.3, at + b * size * 0.3]);
                triangles.push([base, base + 1, base + 2]);
            }
            let cone = NormalCone::of(&positions, &triangles);
            for _ in 0..20 {
                let eye = centre + random_point(&mut rng, 3.0);
                if !cone.faces_away(eye) {
                    continue;
                }
                skipped += 1;
                for t in &triangles {
                    let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3());
                    let n = (b - a).cross(c - a).normalize();
                    for p in [a, b, c] {
                        let d = p - eye.as_dvec3();
                        // Behind the plane by at least the margin.
                        assert!(d.dot(n) > FACING_MARGIN * 0.99 * d.length(), "{d} {n}");
                    }
                }
            }
        }
        assert!(skipped > 5000, "the test reaches the skip: {skipped}");
    }

    #[test]
    fn the_coherent_order_is_a_permutation_whose_batches_skip_most_back_faces() {
        // Shuffled: the order a mesh file gives is anything.
        let mut mesh = sphere_mesh(0.1, 64);
        mesh.triangles.shuffle(&mut SmallRng::seed_from_u64(5));
        let (mut a, mut b) = (mesh.triangles.clone(), coherent_order(&mesh));
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "the same triangles");
        let batches = TriangleBatches::new(&mesh, true).expect("small mesh");
        let in_order = TriangleBatches::in_order(&mesh, &mesh.triangles, true).expect("small mesh");
        // Each lane names a triangle of the mesh, every one once.
        let mut lanes: Vec<[u32; 3]> = (0..batches.batches.len())
            .flat_map(|k| (0..batches.len_of(k)).map(move |l| (k, l)))
            .map(|(k, l)| batches.triangle(k, l))
            .collect();
        lanes.sort_unstable();
        assert_eq!(lanes, a);
        // Triangles in skipped batches, against those that face away one by one.
        let skipped = |b: &TriangleBatches, eye: Vec3| {
            (0..b.batches.len())
                .filter(|&k| b.faces_away(k, Some(eye)))
                .map(|k| b.len_of(k))
                .sum::<usize>()
        };
        for eye in [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.6, -0.5, 0.3)] {
            let away = mesh
                .triangles
                .iter()
                .filter(|t| {
                    let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                    (a - eye).dot((b - a).cross(c - a)) > 0.0
                })
                .count();
            let (coherent, original) = (skipped(&batches, eye), skipped(&in_order, eye));
            assert!(coherent <= away, "{coherent} skipped, {away} face away");
            // Most of the back half goes in whole batches: only the rim's are kept.
            assert!(coherent as f64 > 0.8 * away as f64, "{coherent} of {away}");
            assert!(
                coherent >= original,
                "{coherent} vs {original} in mesh order"
            );
        }
        assert!(!batches.faces_away(0, None), "no eye, nothing skipped");
        let double_sided = TriangleBatches::new(&mesh, false).expect("small mesh");
        assert!(
            (0..double_sided.batches.len()).all(|k| !double_sided.faces_away(k, Some(Vec3::Z)))
        );
    }
}
