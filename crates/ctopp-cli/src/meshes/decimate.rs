//! Vertex clustering: every vertex snapped to the mean of its cell on a cubic grid, triangles
//! that collapse dropped. One cell size for all the robot's meshes, the smallest that brings
//! their total under the vertex and triangle budget (the report page stays bounded).

use std::collections::{HashMap, HashSet};

use crate::meshes::trimesh::TriMesh;

/// Bisection steps on the cell size (a factor 2⁻²⁰ of the robot's size).
const STEPS: usize = 20;

/// `mesh` clustered on cells of edge `cell` (m).
pub fn cluster(mesh: &TriMesh, cell: f64) -> TriMesh {
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut sums: Vec<([f64; 3], f64)> = Vec::new();
    let remap: Vec<u32> = mesh
        .vertices
        .iter()
        .map(|v| {
            let key = v.map(|x| (x / cell).floor() as i64);
            let k = *index.entry(key).or_insert_with(|| {
                sums.push(([0.0; 3], 0.0));
                (sums.len() - 1) as u32
            });
            let (s, n) = &mut sums[k as usize];
            (0..3).for_each(|i| s[i] += v[i]);
            *n += 1.0;
            k
        })
        .collect();
    let vertices = sums.iter().map(|(s, n)| s.map(|x| x / n)).collect();
    let mut seen = HashSet::new();
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| remap[i as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .filter(|t| {
            let mut key = *t;
            key.sort_unstable();
            seen.insert(key)
        })
        .collect();
    TriMesh {
        vertices,
        triangles,
    }
}

fn totals(meshes: &[TriMesh]) -> (usize, usize) {
    meshes.iter().fold((0, 0), |(v, t), m| {
        (v + m.vertices.len(), t + m.triangles.len())
    })
}

/// The meshes, clustered on the smallest common cell that keeps at most `max_vertices`
/// vertices and `max_triangles` triangles in all (unchanged when they already fit).
pub fn within_budget(
    meshes: Vec<TriMesh>,
    max_vertices: usize,
    max_triangles: usize,
) -> Vec<TriMesh> {
    let fits = |m: &[TriMesh]| {
        let (v, t) = totals(m);
        v <= max_vertices && t <= max_triangles
    };
    if fits(&meshes) {
        return meshes;
    }
    let size = meshes
        .iter()
        .flat_map(|m| m.vertices.iter().flatten())
        .fold(0.0f64, |a, x| a.max(x.abs()));
    let at = |cell: f64| -> Vec<TriMesh> { meshes.iter().map(|m| cluster(m, cell)).collect() };
    // `hi` fits (at worst one cell per mesh and octant: empty the meshes if even that is over)
    let (mut lo, mut hi) = (0.0, 4.0 * size.max(1e-3));
    let mut best = at(hi);
    if !fits(&best) {
        return Vec::new();
    }
    for _ in 0..STEPS {
        let mid = (lo + hi) / 2.0;
        let tried = at(mid);
        if fits(&tried) {
            (hi, best) = (mid, tried);
        } else {
            lo = mid;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::meshes::shapes::sphere;

    /// A finely subdivided square plate: `n`×`n` cells, two triangles each.
    pub fn plate(n: usize, size: f64) -> TriMesh {
        let at = |i: usize, j: usize| (i * (n + 1) + j) as u32;
        let vertices = (0..=n)
            .flat_map(|i| {
                (0..=n).map(move |j| [i as f64 * size / n as f64, j as f64 * size / n as f64, 0.0])
            })
            .collect();
        let triangles = (0..n)
            .flat_map(|i| {
                (0..n).flat_map(move |j| {
                    [
                        [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                        [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                    ]
                })
            })
            .collect();
        TriMesh {
            vertices,
            triangles,
        }
    }

    #[test]
    fn clustering_meets_the_budget_and_keeps_the_shape() {
        let big = plate(300, 0.2);
        assert_eq!(big.vertices.len(), 301 * 301);
        let out = within_budget(vec![big, sphere(0.1)], 2000, 4000);
        let (v, t) = totals(&out);
        assert!(v <= 2000 && t <= 4000, "{v} vertices, {t} triangles");
        assert!(v > 500, "the budget is used, not wasted: {v}");
        assert!(out.iter().all(TriMesh::is_valid));
        // vertices stay inside the plate, which still spans its size
        let xs: Vec<f64> = out[0].vertices.iter().map(|p| p[0]).collect();
        let (lo, hi) = xs
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(lo >= 0.0 && hi <= 0.2 && hi - lo > 0.18, "{lo}..{hi}");
        // a mesh within the budget is left alone
        let s = sphere(0.1);
        assert_eq!(within_budget(vec![s.clone()], 2000, 4000), vec![s]);
    }
}
