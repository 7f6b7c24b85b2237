use super::build::cuboid;
use super::*;
use parry3d::query::PointQuery;

fn all() -> Vec<TouchObjectShape> {
    PAPER_OBJECTS
        .iter()
        .map(|n| paper_object(n).expect("paper object"))
        .collect()
}

#[test]
fn paper_objects_are_closed_and_sized_as_documented() {
    // (name, x extent, y extent, height), m.
    let table = [
        ("cyl-1", 0.090, 0.090, 0.135),
        ("cyl-2", 0.080, 0.080, 0.075),
        ("cyl-3", 0.075, 0.075, 0.150),
        ("cyl-4", 0.060, 0.060, 0.220),
        ("box-1", 0.090, 0.035, 0.160),
        ("box-2", 0.090, 0.070, 0.055),
        ("box-3", 0.080, 0.060, 0.160),
        ("spray-1", 0.080, 0.052, 0.250),
        ("spray-2", 0.072, 0.064, 0.270),
        ("spray-3", 0.066, 0.044, 0.220),
    ];
    for (name, x, y, h) in table {
        let s = paper_object(name).expect(name);
        assert_eq!(unmatched_edges(s.mesh()), 0, "{name}");
        assert!(s.volume() > 0.0, "{name}");
        let (lo, hi) = bounds(&s.mesh().positions);
        assert!(
            lo.z.abs() < 1e-6 && (hi.z - h).abs() < 1e-5,
            "{name}: {lo} {hi}"
        );
        // Sprays: the body gives the y extent; the head sticks out along +x, so x is
        // checked on the body only (at mid body height).
        let body: Vec<Vec3> = if name.starts_with("spray") {
            s.mesh()
                .positions
                .iter()
                .copied()
                .filter(|p| (p.z - 0.05).abs() < 0.05)
                .collect()
        } else {
            s.mesh().positions.clone()
        };
        let (blo, bhi) = bounds(&body);
        assert!(
            ((bhi.x - blo.x) - x).abs() < 2e-3,
            "{name}: x {}",
            bhi.x - blo.x
        );
        assert!(
            ((bhi.y - blo.y) - y).abs() < 2e-3,
            "{name}: y {}",
            bhi.y - blo.y
        );
    }
    for s in all() {
        let expect = match s.name() {
            n if n.starts_with("cyl") => Category::Cylinder,
            n if n.starts_with("box") => Category::Box,
            _ => Category::Spray,
        };
        assert_eq!(s.category(), Some(expect));
    }
}

#[test]
fn volumes_match_the_analytic_ones() {
    let pi = std::f64::consts::PI;
    let cyl = paper_object("cyl-3").expect("cyl-3");
    let exact = pi * 0.0375f64.powi(2) * 0.15;
    // 64-gon: area ratio sin(2π/64)·64/(2π).
    let ratio = (2.0 * pi / 64.0).sin() * 64.0 / (2.0 * pi);
    assert!((cyl.volume() / (exact * ratio) - 1.0).abs() < 1e-4);
    let b = paper_object("box-2").expect("box-2");
    assert!((b.volume() / (0.09 * 0.07 * 0.055) - 1.0).abs() < 1e-4);
}

#[test]
fn lofted_faces_face_outward() {
    // Star-shaped loft: every facet is horizontal or faces away from the z axis.
    for s in all() {
        let m = s.mesh();
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(c - a);
            if n.length() < 1e-12 {
                continue;
            }
            let n = n.normalize();
            let centre = (a + b + c) / 3.0;
            let radial = centre.truncate().extend(0.0);
            assert!(
                n.z.abs() > 0.999 || n.dot(radial) > 0.0,
                "{}: {n} at {centre}",
                s.name()
            );
        }
    }
}

#[test]
fn collider_tells_inside_from_outside() {
    for s in all() {
        let c = s.centroid();
        let pose = Pose::IDENTITY;
        let proj = s.collider().project_point(&pose, c, false);
        assert!(proj.is_inside, "{}: centroid", s.name());
        let out = c + Vec3::new(s.radius() + 0.01, 0.0, 0.0);
        assert!(!s.collider().project_point(&pose, out, false).is_inside);
        let above = Vec3::new(0.0, 0.0, s.height() + 0.005);
        let p = s.collider().project_point(&pose, above, false);
        assert!(!p.is_inside && ((p.point - above).length() - 0.005).abs() < 1e-4);
    }
    // Just under the spray head's overhang: outside; just above it: inside.
    let s = paper_object("spray-1").expect("spray-1");
    let under = Vec3::new(0.035, 0.0, 0.199);
    let over = Vec3::new(0.035, 0.0, 0.201);
    assert!(
        !s.collider()
            .project_point(&Pose::IDENTITY, under, false)
            .is_inside
    );
    assert!(
        s.collider()
            .project_point(&Pose::IDENTITY, over, false)
            .is_inside
    );
}

#[test]
fn only_the_low_objects_lose_heights() {
    for s in all() {
        let c = f64::from(s.centroid().z);
        let n = [-0.05, -0.03, -0.01, 0.01, 0.03, 0.05]
            .iter()
            .filter(|o| s.valid_height(c + **o))
            .count();
        let expect = match s.name() {
            "cyl-2" => 3,
            "box-2" => 2,
            _ => 6,
        };
        assert_eq!(n, expect, "{}: centroid {c}", s.name());
    }
}

#[test]
fn from_mesh_recentres_and_rejects_open_meshes() {
    let mut m = cuboid(0.1, 0.05, 0.02);
    for p in &mut m.positions {
        *p += Vec3::new(1.0, -2.0, 0.5);
    }
    let s = TouchObjectShape::from_mesh("slab", m.clone()).expect("closed");
    let (lo, hi) = bounds(&s.mesh().positions);
    assert!(lo.z.abs() < 1e-6 && (lo.x + hi.x).abs() < 1e-6 && (lo.y + hi.y).abs() < 1e-6);
    assert_eq!(s.category(), None);
    // A small hole is capped …
    let mut holed = m.clone();
    holed.triangles.pop();
    let capped = TouchObjectShape::from_mesh("holed", holed).expect("a small hole is capped");
    assert!((capped.volume() - s.volume()).abs() < 1e-3 * s.volume());
    // … an open sheet (caps as large as the surface) is not.
    let sheet = TriMesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    assert!(matches!(
        TouchObjectShape::from_mesh("open", sheet),
        Err(ObjectError::NotClosed { .. })
    ));
    let mut flipped = m;
    for t in &mut flipped.triangles {
        t.swap(1, 2);
    }
    assert!(matches!(
        TouchObjectShape::from_mesh("flipped", flipped),
        Err(ObjectError::InsideOut { .. })
    ));
    assert!(matches!(
        TouchObjectShape::from_mesh("empty", TriMesh::default()),
        Err(ObjectError::Empty)
    ));
    assert!(paper_object("mug").is_none());
}

#[test]
fn move_by_turns_about_the_object_axis() {
    let mut o = TouchObject::new(
        paper_object("box-3").expect("box-3"),
        ObjectPose::new(0.5, 0.1, 0.0),
    );
    let c0 = o.world_centroid();
    o.move_by(0.01, -0.02, 0.3);
    let c1 = o.world_centroid();
    assert!((c1 - c0 - Vec3::new(0.01, -0.02, 0.0)).length() < 1e-5);
    let m = o.world_mesh();
    let (lo, hi) = bounds(&m.positions);
    let (wlo, whi) = o.world_bounds();
    assert!((lo - wlo).length() < 1e-6 && (hi - whi).length() < 1e-6);
}

#[test]
fn triangle_soups_from_stl_files_work() {
    // STL stores every triangle with its own three vertices.
    let welded = cuboid(0.06, 0.04, 0.1);
    let soup = TriMesh {
        positions: welded
            .triangles
            .iter()
            .flat_map(|t| t.map(|i| welded.positions[i as usize]))
            .collect(),
        triangles: (0..welded.triangles.len() as u32)
            .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
            .collect(),
    };
    let s = TouchObjectShape::from_mesh("soup", soup).expect("closed after welding");
    let c = s.collider();
    let inside = Vec3::new(0.029, 0.0, 0.05);
    let outside = Vec3::new(0.031, 0.0, 0.05);
    let near_edge = Vec3::new(0.0295, 0.0195, 0.0995);
    assert!(c.project_point(&Pose::IDENTITY, inside, false).is_inside);
    assert!(!c.project_point(&Pose::IDENTITY, outside, false).is_inside);
    assert!(c.project_point(&Pose::IDENTITY, near_edge, false).is_inside);
    assert!((s.volume() - 0.06 * 0.04 * 0.1).abs() < 1e-9);
}
