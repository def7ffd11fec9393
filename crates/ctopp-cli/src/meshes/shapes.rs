//! The URDF's primitive shapes as triangle meshes (centred on their frame, cylinders along z):
//! coarse, since they are drawn for orientation, not measured.

use std::f64::consts::TAU;

use crate::meshes::trimesh::TriMesh;

/// Segments around a cylinder or sphere.
const AROUND: usize = 16;
/// Rings from pole to pole of a sphere.
const RINGS: usize = 8;

/// A box of edge lengths `size`.
pub fn cuboid(size: [f64; 3]) -> TriMesh {
    let h = size.map(|s| s / 2.0);
    let vertices = (0..8)
        .map(|k| {
            [
                if k & 1 == 0 { -h[0] } else { h[0] },
                if k & 2 == 0 { -h[1] } else { h[1] },
                if k & 4 == 0 { -h[2] } else { h[2] },
            ]
        })
        .collect();
    // two triangles per face, outward
    let triangles = vec![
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
    TriMesh {
        vertices,
        triangles,
    }
}

/// A closed cylinder of `radius` and `length` along z.
pub fn cylinder(radius: f64, length: f64) -> TriMesh {
    let mut vertices = vec![[0.0, 0.0, -length / 2.0], [0.0, 0.0, length / 2.0]];
    for k in 0..AROUND {
        let a = TAU * k as f64 / AROUND as f64;
        let (x, y) = (radius * a.cos(), radius * a.sin());
        vertices.push([x, y, -length / 2.0]);
        vertices.push([x, y, length / 2.0]);
    }
    let mut triangles = Vec::new();
    for k in 0..AROUND {
        let (b0, t0) = (2 + 2 * k as u32, 3 + 2 * k as u32);
        let next = (k + 1) % AROUND;
        let (b1, t1) = (2 + 2 * next as u32, 3 + 2 * next as u32);
        triangles.extend([[0, b1, b0], [1, t0, t1], [b0, b1, t0], [t0, b1, t1]]);
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// A sphere of `radius` (latitude-longitude rings).
pub fn sphere(radius: f64) -> TriMesh {
    let mut vertices = Vec::new();
    for r in 0..=RINGS {
        let polar = std::f64::consts::PI * r as f64 / RINGS as f64;
        for k in 0..AROUND {
            let a = TAU * k as f64 / AROUND as f64;
            vertices.push([
                radius * polar.sin() * a.cos(),
                radius * polar.sin() * a.sin(),
                radius * polar.cos(),
            ]);
        }
    }
    let at = |r: usize, k: usize| (r * AROUND + k % AROUND) as u32;
    let mut triangles = Vec::new();
    for r in 0..RINGS {
        for k in 0..AROUND {
            triangles.push([at(r, k), at(r + 1, k), at(r + 1, k + 1)]);
            triangles.push([at(r, k), at(r + 1, k + 1), at(r, k + 1)]);
        }
    }
    TriMesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn extent(m: &TriMesh, axis: usize) -> f64 {
        let v = m.vertices.iter().map(|p| p[axis]);
        v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
    }

    #[test]
    fn shapes_have_their_sizes_and_valid_triangles() {
        let b = cuboid([0.1, 0.2, 0.3]);
        assert_eq!((b.vertices.len(), b.triangles.len()), (8, 12));
        for (axis, want) in [0.1, 0.2, 0.3].into_iter().enumerate() {
            assert!((extent(&b, axis) - want).abs() < 1e-15);
        }
        let c = cylinder(0.05, 0.4);
        assert!((extent(&c, 2) - 0.4).abs() < 1e-15 && (extent(&c, 0) - 0.1).abs() < 1e-15);
        let s = sphere(0.2);
        assert!((extent(&s, 2) - 0.4).abs() < 1e-15);
        assert!(s
            .vertices
            .iter()
            .all(|p| (p.iter().map(|x| x * x).sum::<f64>().sqrt() - 0.2).abs() < 1e-12));
        for m in [b, c, s] {
            assert!(m.is_valid());
        }
    }
}
