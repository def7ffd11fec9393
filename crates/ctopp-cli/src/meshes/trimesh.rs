//! A triangle mesh in one frame (m): what every mesh source (files, URDF shapes) becomes before
//! it is placed on a link and drawn.

use nalgebra::{Isometry3, Point3};

/// Vertices and triangles (indices into the vertices).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// The mesh scaled per axis, then placed at `pose` (a URDF `<visual>`'s scale and origin).
    pub fn placed(mut self, scale: [f64; 3], pose: &Isometry3<f64>) -> Self {
        for v in &mut self.vertices {
            let p = Point3::new(v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]);
            *v = (pose * p).coords.into();
        }
        self
    }

    /// The vertices moved by `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Vec<[f64; 3]> {
        self.vertices
            .iter()
            .map(|v| (pose * Point3::from(*v)).coords.into())
            .collect()
    }

    /// Adds `other`'s triangles to this mesh (another visual of the same link).
    pub fn append(&mut self, other: TriMesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend(other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    /// Whether every triangle names existing vertices and every vertex is finite.
    pub fn is_valid(&self) -> bool {
        let n = self.vertices.len() as u32;
        self.triangles.iter().flatten().all(|&i| i < n)
            && self.vertices.iter().flatten().all(|x| x.is_finite())
    }
}
