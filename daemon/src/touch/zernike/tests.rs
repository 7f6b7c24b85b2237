//! Tests for the 3-D Zernike module (child module: uses private kernels).

use super::*;
use glam::DQuat;

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let floor = 1e-12 * a.iter().chain(b).fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(floor))
        .fold(0.0, f64::max)
}

/// Voxelise `inside` (metres) on a grid of `n³` voxels centred on the origin.
fn voxelise(n: usize, h: f64, offset: DVec3, inside: impl Fn(DVec3) -> bool) -> VoxelGrid {
    let origin = DVec3::splat(-0.5 * (n as f64 - 1.0) * h) + offset;
    VoxelGrid::from_fn(origin, h, [n; 3], inside)
}

/// +90° about axis 0/1/2 (x/y/z) by exact index permutation:
/// x: (x,y,z)->(x,−z,y); y: ->(z,y,−x); z: ->(−y,x,z).
fn rotate90(g: &VoxelGrid, axis: usize) -> VoxelGrid {
    type IndexMap = fn([usize; 3], [usize; 3]) -> [usize; 3];
    let [nx, ny, nz] = g.dims;
    let (dims, map): ([usize; 3], IndexMap) = match axis {
        0 => ([nx, nz, ny], |[i, j, k], [_, _, nz]| [i, nz - 1 - k, j]),
        1 => ([nz, ny, nx], |[i, j, k], [nx, _, _]| [k, j, nx - 1 - i]),
        _ => ([ny, nx, nz], |[i, j, k], [_, ny, _]| [ny - 1 - j, i, k]),
    };
    let mut out = VoxelGrid::new(g.origin, g.spacing, dims);
    g.for_each_occupied(|i, j, k| {
        let [a, b, c] = map([i as usize, j as usize, k as usize], g.dims);
        let idx = out.index(a, b, c);
        out.occupied[idx] = true;
    });
    out
}

/// L-shaped union of boxes plus an off-centre ball, in voxel units; no symmetry.
/// `shift` (whole voxels) moves the shape within a grid of `dims`.
fn asymmetric_grid(shift: DVec3, dims: [usize; 3]) -> VoxelGrid {
    VoxelGrid::from_fn(DVec3::ZERO, 1.0, dims, |p| {
        let p = p - shift;
        let in_box = |lo: [f64; 3], hi: [f64; 3]| (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]);
        in_box([2.0, 3.0, 4.0], [14.0, 7.0, 8.0])
            || in_box([2.0, 3.0, 4.0], [6.0, 20.0, 10.0])
            || p.distance(DVec3::new(12.0, 15.0, 20.0)) <= 5.0
    })
}

fn binom(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// N&K eq. 6: q_kl^v, literally.
fn nk_radial(n: usize, l: usize, r: f64) -> f64 {
    let k = (n - l) / 2;
    let pre = (-1f64).powi(k as i32) / 4f64.powi(k as i32)
        * ((2 * l + 4 * k + 3) as f64 / 3.0).sqrt()
        * binom(2 * k, k);
    (0..=k)
        .map(|v| {
            let q = pre * (-1f64).powi(v as i32) * binom(k, v) * binom(2 * (k + l + v) + 1, 2 * k)
                / binom(k + l + v, k);
            q * r.powi((2 * v + l) as i32)
        })
        .sum()
}

fn point_norms(z: &Zernike3d, points: &[DVec3]) -> Vec<f64> {
    let mut acc = vec![[0.0; 2]; z.slots.len()];
    let mut rad = vec![0.0; z.radial.len()];
    points
        .iter()
        .for_each(|&p| z.accumulate(p, &mut acc, &mut rad));
    z.norms_from_acc(&acc, 1.0)
}

#[test]
fn single_point_matches_nk_radial_and_harmonic_normalisation() {
    // One point at radius r: ‖Ω_nl‖ = |R_nl(r)| sqrt((2l+1)/(4π)) (addition theorem).
    let z = Zernike3d::new(10);
    assert_eq!(z.descriptor_len(), 36);
    for &r in &[0.0, 0.13, 0.5, 0.77, 0.99, 1.0] {
        let p = DVec3::new(0.3, -0.5, 0.81).normalize() * r;
        let norms = point_norms(&z, &[p]);
        for n in 0..=10 {
            for l in (n % 2..=n).step_by(2) {
                let want = nk_radial(n, l, r).abs() * ((2 * l + 1) as f64 / (4.0 * PI)).sqrt();
                let got = norms[pair_index(n, l)];
                assert!(
                    (got - want).abs() < 1e-11 * (1.0 + want),
                    "n={n} l={l} r={r}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn harmonics_match_closed_forms() {
    let z = Zernike3d::new(4);
    let p = DVec3::new(0.3, -0.4, 0.5);
    let mut acc = vec![[0.0; 2]; z.slots.len()];
    let mut rad = vec![0.0; z.radial.len()];
    z.accumulate(p, &mut acc, &mut rad);
    let (r, ct) = (p.length(), p.z / p.length());
    let (st, phi) = ((1.0 - ct * ct).sqrt(), p.y.atan2(p.x));
    // Standard table, Condon–Shortley phase: (l, m, N·P_l^m(cosθ)).
    let (c2, s2) = (ct * ct, st * st);
    let table = [
        (0, 0, 0.5 / PI.sqrt()),
        (1, 0, 0.5 * (3.0 / PI).sqrt() * ct),
        (1, 1, -0.5 * (1.5 / PI).sqrt() * st),
        (2, 0, 0.25 * (5.0 / PI).sqrt() * (3.0 * c2 - 1.0)),
        (2, 1, -0.5 * (7.5 / PI).sqrt() * st * ct),
        (2, 2, 0.25 * (7.5 / PI).sqrt() * s2),
        (3, 0, 0.25 * (7.0 / PI).sqrt() * (5.0 * c2 - 3.0) * ct),
        (3, 1, -0.125 * (21.0 / PI).sqrt() * st * (5.0 * c2 - 1.0)),
        (3, 2, 0.25 * (52.5 / PI).sqrt() * s2 * ct),
        (3, 3, -0.125 * (35.0 / PI).sqrt() * s2 * st),
        (4, 4, 3.0 / 16.0 * (17.5 / PI).sqrt() * s2 * s2),
    ];
    for (l, m, y) in table {
        let s = z.slots.iter().position(|&s| s == (pair_index(l, l), m));
        let s = s.unwrap();
        // Slot (n = l) holds sqrt((2l+3)/3) · conj(r^l Y_l^m).
        let f = ((2 * l + 3) as f64 / 3.0).sqrt() * r.powi(l as i32) * y;
        let (re, im) = (f * (m as f64 * phi).cos(), -f * (m as f64 * phi).sin());
        assert!(
            (acc[s][0] - re).abs() < 1e-13 && (acc[s][1] - im).abs() < 1e-13,
            "l={l} m={m}"
        );
    }
}

#[test]
fn point_set_norms_invariant_under_arbitrary_rotation() {
    // Exact for point masses, so this pins the relative normalisation across m.
    let z = Zernike3d::new(10);
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let pts: Vec<DVec3> = (0..40)
        .map(|_| DVec3::new(rnd(), rnd(), rnd()) * 0.55)
        .collect();
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 0.83);
    let rotated: Vec<DVec3> = pts.iter().map(|&p| q * p).collect();
    let (a, b) = (point_norms(&z, &pts), point_norms(&z, &rotated));
    assert!(rel_err(&a, &b) < 1e-10, "{}", rel_err(&a, &b));
    // Sanity: a reflection-free but different shape does change the norms.
    let scaled: Vec<DVec3> = pts.iter().map(|&p| p * DVec3::new(1.0, 1.0, 0.7)).collect();
    assert!(rel_err(&a, &point_norms(&z, &scaled)) > 1e-2);
}

#[test]
fn voxel_rotation_by_90_degrees_is_invariant() {
    let z = Zernike3d::new(10);
    let g = asymmetric_grid(DVec3::ZERO, [22, 26, 30]);
    let base = z.descriptor(&g).unwrap();
    for axis in 0..3 {
        let rot = rotate90(&g, axis);
        assert_ne!(rot.dims, g.dims);
        let err = rel_err(&base.norms, &z.descriptor(&rot).unwrap().norms);
        assert!(err < 1e-6, "axis {axis}: {err}");
    }
    let xyz = rotate90(&rotate90(&rotate90(&g, 0), 1), 2);
    assert!(rel_err(&base.norms, &z.descriptor(&xyz).unwrap().norms) < 1e-6);
}

#[test]
fn whole_voxel_translation_is_invariant() {
    let z = Zernike3d::new(10);
    let g = asymmetric_grid(DVec3::ZERO, [22, 26, 30]);
    let shifted = asymmetric_grid(DVec3::new(3.0, -2.0, 1.0), [25, 26, 31]);
    assert_eq!(shifted.occupied_count(), g.occupied_count());
    let (a, b) = (z.descriptor(&g).unwrap(), z.descriptor(&shifted).unwrap());
    let err = rel_err(&a.norms, &b.norms);
    assert!(err < 1e-9, "{err}");
}

#[test]
fn ball_matches_analytic_moments() {
    // Ball of radius 20 voxels (integer centres, so the voxelisation is exactly
    // symmetric) mapped with a fixed radius so that it has radius ρ in the unit ball:
    // Ω_00^0 = ρ³/√(4π) and, from R_20 = √(7/3)(5r² − 3)/2,
    // Ω_20^0 = 3/√(4π) · √(7/3)/2 · (ρ⁵ − ρ³). All l > 0 moments vanish.
    let z = Zernike3d::new(10);
    let g = VoxelGrid::from_fn(DVec3::splat(-21.0), 1.0, [43; 3], |p| {
        p.length_squared() <= 400.0
    });
    let c = 1.0 / (4.0 * PI).sqrt();
    let rho = 0.75;
    let d = z.descriptor_with_radius(&g, 20.0 / rho).unwrap();
    let w00 = rho.powi(3) * c;
    let w20 = 3.0 * c * (7.0f64 / 3.0).sqrt() / 2.0 * (rho.powi(5) - rho.powi(3)).abs();
    let (g00, g20) = (d.norm(0, 0).unwrap(), d.norm(2, 0).unwrap());
    assert!((g00 / w00 - 1.0).abs() < 0.01, "{g00} vs {w00}");
    assert!((g20 / w20 - 1.0).abs() < 0.01, "{g20} vs {w20}");
    for n in 1..=10 {
        for l in (n % 2..=n).step_by(2).filter(|&l| l % 2 == 1 || l == 2) {
            assert!(d.norm(n, l).unwrap() < 1e-12 * g00, "n={n} l={l}");
        }
    }
    // Default normalisation: radius 2·rms = 2√(3/5)·20 for a solid ball.
    let d = z.descriptor(&g).unwrap();
    let rho = 1.0 / (2.0 * 0.6f64.sqrt());
    assert!((d.radius / 20.0 * rho - 1.0).abs() < 0.01, "{}", d.radius);
    assert!((d.norm(0, 0).unwrap() / (rho.powi(3) * c) - 1.0).abs() < 0.01);
}

#[test]
fn sphere_cube_cylinder_are_distinct() {
    // Björkman-like setting: ~10 cm objects at 0.75 cm voxels (sphere ⌀10, cube 8.6,
    // cylinder ⌀8 × 12 cm). Variants: sub-voxel offsets and 0.70 / 0.80 cm voxels.
    let z = Zernike3d::new(10);
    let shapes: [&dyn Fn(DVec3) -> bool; 3] = [
        &|p| p.length() <= 0.05,
        &|p| p.abs().max_element() <= 0.043,
        &|p| p.truncate().length() <= 0.04 && p.z.abs() <= 0.06,
    ];
    let variants = [
        (0.0075, DVec3::ZERO),
        (0.0075, DVec3::new(0.37, 0.21, 0.13)),
        (0.0070, DVec3::new(0.1, 0.45, 0.3)),
        (0.0080, DVec3::splat(0.5)),
    ];
    let descs: Vec<Vec<ZernikeDescriptor>> = shapes
        .iter()
        .map(|f| {
            variants
                .iter()
                .map(|&(h, o)| z.descriptor(&voxelise(24, h, o * h, f)).unwrap())
                .collect()
        })
        .collect();
    let max_within = |a: usize| {
        descs[a]
            .iter()
            .flat_map(|x| descs[a].iter().map(|y| x.distance(y)))
            .fold(0.0, f64::max)
    };
    let mut cross = f64::INFINITY;
    for a in 0..3 {
        for b in (a + 1)..3 {
            for x in &descs[a] {
                cross = descs[b].iter().map(|y| x.distance(y)).fold(cross, f64::min);
            }
        }
    }
    let (sphere, within) = (max_within(0), (0..3).map(max_within).fold(0.0, f64::max));
    // Measured: sphere noise 0.0050, any-class noise 0.0112 (a voxelised cube becomes an
    // unequal box), closest cross pair 0.0442 — i.e. 8.8× and 3.9×.
    assert!(cross > 5.0 * sphere, "sphere noise {sphere}, cross {cross}");
    // Nearest-neighbour separable with margin: every within-class distance < half the
    // smallest cross-class distance.
    assert!(cross > 2.0 * within, "within {within}, cross {cross}");
}

#[test]
fn errors_instead_of_panics() {
    let z = Zernike3d::new(10);
    let mut g = VoxelGrid::new(DVec3::ZERO, 0.01, [4, 5, 6]);
    assert_eq!(z.descriptor(&g), Err(ZernikeError::EmptyGrid));
    assert_eq!(
        z.descriptor(&VoxelGrid::new(DVec3::ZERO, 0.01, [0, 5, 6])),
        Err(ZernikeError::EmptyGrid)
    );
    g.occupied[7] = true;
    assert!(z.descriptor(&g).is_ok()); // a single voxel is a valid (tiny) shape
    g.spacing = 0.0;
    assert_eq!(z.descriptor(&g), Err(ZernikeError::InvalidSpacing(0.0)));
    g.spacing = 0.01;
    g.occupied.pop();
    assert!(matches!(
        z.descriptor(&g),
        Err(ZernikeError::SizeMismatch { .. })
    ));
    let shell = VoxelGrid::from_fn(DVec3::ZERO, 1.0, [9; 3], |p| {
        (p - DVec3::splat(4.0)).length() > 3.5
    });
    assert_eq!(
        z.descriptor_with_radius(&shell, 2.0),
        Err(ZernikeError::NothingInBall)
    );
    assert!(matches!(
        z.descriptor_with_radius(&shell, f64::NAN),
        Err(ZernikeError::InvalidRadius(_))
    ));
}

#[test]
fn lower_order_is_prefix_and_accessors() {
    let g = asymmetric_grid(DVec3::ZERO, [22, 26, 30]);
    let (lo, hi) = (
        Zernike3d::new(4).descriptor(&g).unwrap(),
        Zernike3d::new(10).descriptor(&g).unwrap(),
    );
    assert_eq!(lo.norms.len(), 9);
    assert!(rel_err(&lo.norms, &hi.norms[..9]) < 1e-12);
    assert!(lo.distance(&hi) < 1e-12);
    assert_eq!(hi.norm(10, 10), hi.norms.last().copied());
    assert_eq!(hi.norm(3, 2), None);
    assert_eq!(hi.norm(11, 1), None);
}
