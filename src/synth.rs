//! Synthetic meshes with known answers: icosphere, torus, open cylinder, cube, bow-tie,
//! and the demo class, a procedurally posed articulated "finger" whose poses share one
//! connectivity and differ by near-isometric bending at two joints.

use std::collections::HashMap;
use std::f64::consts::PI;

use crate::mesh::Mesh;

/// Icosahedron subdivided `level` times, on the sphere of radius `r` (closed, genus 0).
pub fn icosphere(level: u32, r: f64) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pos: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        for &[a, b, c] in &tris {
            let mut m = |i: u32, j: u32| {
                *mid.entry(crate::mesh::ordered(i, j)).or_insert_with(|| {
                    let (p, q) = (pos[i as usize], pos[j as usize]);
                    pos.push([
                        (p[0] + q[0]) / 2.0,
                        (p[1] + q[1]) / 2.0,
                        (p[2] + q[2]) / 2.0,
                    ]);
                    (pos.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    for p in &mut pos {
        let n = crate::mesh::norm(*p);
        *p = p.map(|x| x * r / n);
    }
    Mesh::new(pos, tris)
}

/// Torus with `n` segments around the main circle (radius `big_r`) and `m` around the tube
/// (radius `small_r`): closed, genus 1, 2nm triangles.
pub fn torus(n: u32, m: u32, big_r: f64, small_r: f64) -> Mesh {
    let mut pos = Vec::new();
    for i in 0..n {
        let u = 2.0 * PI * i as f64 / n as f64;
        for j in 0..m {
            let v = 2.0 * PI * j as f64 / m as f64;
            let rr = big_r + small_r * v.cos();
            pos.push([rr * u.cos(), rr * u.sin(), small_r * v.sin()]);
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..m {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh::new(pos, tris)
}

/// Open cylinder (two boundary loops): `n` vertices around, `rings` rings along z ∈ [0, h].
pub fn open_cylinder(n: u32, rings: u32, r: f64, h: f64) -> Mesh {
    let mut pos = Vec::new();
    for k in 0..rings {
        let z = h * k as f64 / (rings - 1) as f64;
        for i in 0..n {
            let a = 2.0 * PI * i as f64 / n as f64;
            pos.push([r * a.cos(), r * a.sin(), z]);
        }
    }
    let id = |k: u32, i: u32| k * n + (i % n);
    let mut tris = Vec::new();
    for k in 0..rings - 1 {
        for i in 0..n {
            tris.push([id(k, i), id(k, i + 1), id(k + 1, i + 1)]);
            tris.push([id(k, i), id(k + 1, i + 1), id(k + 1, i)]);
        }
    }
    Mesh::new(pos, tris)
}

/// Unit cube, 8 vertices and 12 outward-facing triangles.
pub fn cube() -> Mesh {
    let pos = (0..8)
        .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
        .collect();
    let tris = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    Mesh::new(pos, tris)
}

/// Two triangles sharing one vertex (a non-manifold "bow-tie" vertex).
pub fn bow_tie() -> Mesh {
    Mesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
            [-1.0, -1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ],
        vec![[0, 2, 1], [0, 4, 3]],
    )
}

/// Three triangles on one edge (a non-manifold "fin" edge).
pub fn fin() -> Mesh {
    Mesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
            [0.5, 0.0, 1.0],
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
}

/// Concatenation of two meshes (indices of the second shifted).
pub fn union(a: &Mesh, b: &Mesh) -> Mesh {
    let off = a.n_vertices() as u32;
    let mut m = a.clone();
    m.normals = None;
    m.positions.extend_from_slice(&b.positions);
    m.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + off)));
    m
}

/// Joint angles (radians) of the demo poses: two joints at 1/3 and 2/3 of the length.
pub const FINGER_POSES: [[f64; 2]; 5] = [
    [0.0, 0.0],
    [0.5, 0.35],
    [1.05, -0.5],
    [0.9, 0.6],
    [-0.6, 0.9],
];

const LENGTH: f64 = 4.0;
const RADIUS: f64 = 0.22;
/// Semi-axes of the cross-section over the radius: in the bending plane, and out of it on
/// the back (z > 0) and on the palm (z < 0).
const WIDTH: f64 = 1.2;
const BACK: f64 = 0.9;
const PALM: f64 = 0.65;
/// Width of the logistic angle profile at a joint: curvature peaks at angle / (4 width).
const JOINT_WIDTH: f64 = 0.45;

/// The demo class: a closed, rounded tube (length 4, an elliptic cross-section of
/// semi-axes about 0.26 and 0.2 at the base, tapering by 30 % to the tip and flatter on
/// one side; `rings` × `around` vertices plus two poles) bent at two joints by `angles`.
/// Every pose has the same connectivity; bending only at smooth joints keeps it
/// near-isometric.
pub fn finger(angles: [f64; 2], rings: u32, around: u32) -> Mesh {
    let joints = [LENGTH / 3.0, 2.0 * LENGTH / 3.0];
    let theta = |s: f64| -> f64 {
        joints
            .iter()
            .zip(angles)
            .map(|(&j, a)| a / (1.0 + (-(s - j) / JOINT_WIDTH).exp()))
            .sum()
    };
    // Centre line by integrating the unit tangent (cos θ, sin θ, 0) on a fine grid.
    let steps = 4000;
    let ds = LENGTH / steps as f64;
    let mut line = Vec::with_capacity(steps + 1);
    let (mut x, mut y) = (0.0, 0.0);
    line.push([0.0, 0.0]);
    for k in 0..steps {
        let t = theta((k as f64 + 0.5) * ds);
        x += t.cos() * ds;
        y += t.sin() * ds;
        line.push([x, y]);
    }
    let at = |s: f64| -> ([f64; 3], f64) {
        let f = (s / ds).clamp(0.0, steps as f64);
        let k = (f.floor() as usize).min(steps - 1);
        let w = f - k as f64;
        let p = [
            line[k][0] * (1.0 - w) + line[k + 1][0] * w,
            line[k][1] * (1.0 - w) + line[k + 1][1] * w,
            0.0,
        ];
        (p, theta(s))
    };
    let mut pos = Vec::new();
    let (start, _) = at(0.0);
    pos.push(start);
    for k in 1..=rings {
        let u = k as f64 / (rings + 1) as f64;
        let s = u * LENGTH;
        // Rounded ends: radius profile of a superellipse.
        let rho = RADIUS * (1.0 - (2.0 * u - 1.0).abs().powi(6)).powf(1.0 / 6.0);
        let (c, t) = at(s);
        let n = [-t.sin(), t.cos(), 0.0];
        // An elliptic cross-section that tapers towards the tip and is flatter on the palm
        // side (z < 0): no rotational symmetry, so no eigenvalues close to repeated.
        let taper = 1.0 - 0.3 * u;
        for i in 0..around {
            let phi = 2.0 * PI * i as f64 / around as f64;
            let width = WIDTH * rho * taper;
            let height = rho * taper * if phi.sin() > 0.0 { BACK } else { PALM };
            pos.push([
                c[0] + width * phi.cos() * n[0],
                c[1] + width * phi.cos() * n[1],
                height * phi.sin(),
            ]);
        }
    }
    let (end, _) = at(LENGTH);
    pos.push(end);
    let last = (pos.len() - 1) as u32;
    let id = |k: u32, i: u32| 1 + (k - 1) * around + (i % around);
    let mut tris = Vec::new();
    for i in 0..around {
        tris.push([0, id(1, i + 1), id(1, i)]);
    }
    for k in 1..rings {
        for i in 0..around {
            tris.push([id(k, i), id(k, i + 1), id(k + 1, i + 1)]);
            tris.push([id(k, i), id(k + 1, i + 1), id(k + 1, i)]);
        }
    }
    for i in 0..around {
        tris.push([last, id(rings, i), id(rings, i + 1)]);
    }
    Mesh::new(pos, tris)
}

/// The demo class at its default resolution: `(name, mesh)` for `finger0 … finger4`.
pub fn finger_class() -> Vec<(String, Mesh)> {
    FINGER_POSES
        .iter()
        .enumerate()
        .map(|(i, a)| (format!("finger{i}"), finger(*a, 90, 40)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts() {
        let s = icosphere(2, 1.0);
        assert_eq!((s.n_vertices(), s.n_faces()), (162, 320));
        let t = torus(12, 8, 2.0, 0.5);
        assert_eq!((t.n_vertices(), t.n_faces()), (96, 192));
        let f = finger([0.3, 0.2], 10, 8);
        assert_eq!(f.n_vertices(), 82);
        assert_eq!(f.n_faces(), 2 * 82 - 4);
    }

    #[test]
    fn icosphere_area_converges_to_sphere() {
        let a = icosphere(4, 1.0).area();
        assert!((a - 4.0 * PI).abs() / (4.0 * PI) < 0.01, "{a}");
    }

    #[test]
    fn finger_poses_are_near_isometric() {
        let rest = finger(FINGER_POSES[0], 40, 16);
        for p in &FINGER_POSES[1..] {
            let bent = finger(*p, 40, 16);
            assert_eq!(rest.triangles, bent.triangles);
            let (mut worst, mut sum, edges) = (0.0f64, 0.0, rest.edges());
            for &(i, j) in &edges {
                let l0 = crate::mesh::dist(rest.positions[i as usize], rest.positions[j as usize]);
                let l1 = crate::mesh::dist(bent.positions[i as usize], bent.positions[j as usize]);
                worst = worst.max((l1 / l0 - 1.0).abs());
                sum += (l1 / l0 - 1.0).abs();
            }
            // Bending a tube of radius r stretches its sides by at most r·κ, κ ≤ Σ|a|/(4w).
            let kappa = p.iter().map(|a| a.abs()).sum::<f64>() / (4.0 * JOINT_WIDTH);
            assert!(
                worst <= 1.05 * RADIUS * kappa,
                "edge stretch {worst} > r·κ = {}",
                RADIUS * kappa
            );
            let mean = sum / edges.len() as f64;
            assert!(mean < 0.03, "mean edge stretch {mean}");
            assert!(
                (bent.area() / rest.area() - 1.0).abs() < 0.01,
                "area ratio {}",
                bent.area() / rest.area()
            );
        }
    }
}
