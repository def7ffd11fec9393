//! Mesh files (STL binary and ASCII, COLLADA `.dae`, OBJ) read through a size cap with the
//! `mesh-loader` crate, as one triangle mesh in the file's units converted to metres.

use std::io::Read;
use std::path::Path;

use crate::meshes::trimesh::TriMesh;

/// Largest mesh file read (an OBJ's material file too); larger ones are skipped with a note.
pub const MAX_MESH_FILE_BYTES: u64 = 64 << 20;

/// Why a mesh file gave no mesh.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshError {
    /// Over [`MAX_MESH_FILE_BYTES`].
    TooLarge(u64),
    /// Unreadable, of an unknown format, or malformed.
    Unreadable(String),
}

/// The file's bytes, refusing more than `cap`.
fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, MeshError> {
    let io = |e: std::io::Error| MeshError::Unreadable(e.to_string());
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len > cap {
        return Err(MeshError::TooLarge(len));
    }
    let mut bytes = Vec::new();
    file.take(cap + 1).read_to_end(&mut bytes).map_err(io)?;
    match bytes.len() as u64 {
        n if n > cap => Err(MeshError::TooLarge(n)),
        _ => Ok(bytes),
    }
}

/// Reads the mesh file at `path` (its format from its name and contents).
pub fn read_mesh(path: &Path) -> Result<TriMesh, MeshError> {
    let bytes = read_capped(path, MAX_MESH_FILE_BYTES)?;
    let reader = |p: &Path| {
        read_capped(p, MAX_MESH_FILE_BYTES).map_err(|e| std::io::Error::other(format!("{e:?}")))
    };
    let scene = mesh_loader::Loader::default()
        .merge_meshes(true)
        .load_from_slice_with_reader(&bytes, path, reader)
        .map_err(|e| MeshError::Unreadable(e.to_string()))?;
    let mut out = TriMesh::default();
    for mesh in scene.meshes {
        out.append(TriMesh {
            vertices: mesh.vertices.iter().map(|v| v.map(f64::from)).collect(),
            triangles: mesh.faces,
        });
    }
    if out.triangles.is_empty() {
        return Err(MeshError::Unreadable("no triangles in the file".into()));
    }
    if !out.is_valid() {
        return Err(MeshError::Unreadable(
            "a face names a missing vertex, or a vertex is not finite".into(),
        ));
    }
    Ok(out)
}

/// A binary STL of `triangles` (for tests and fixtures).
pub fn binary_stl(triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        out.extend([0u8; 12]);
        for v in t {
            for x in v {
                out.extend(x.to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];

    #[test]
    fn stl_binary_ascii_and_obj_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let bin = dir.path().join("t.stl");
        std::fs::write(&bin, binary_stl(&[TRIANGLE, TRIANGLE])).unwrap();
        let m = read_mesh(&bin).unwrap();
        assert_eq!(m.triangles.len(), 2);
        assert!(m.vertices.contains(&[0.0, 2.0, 0.0]));
        let ascii = dir.path().join("a.stl");
        std::fs::write(&ascii, "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 3 0\nendloop\nendfacet\nendsolid t\n").unwrap();
        let m = read_mesh(&ascii).unwrap();
        assert_eq!(m.triangles.len(), 1);
        assert!(m.vertices.contains(&[0.0, 3.0, 0.0]));
        let obj = dir.path().join("q.obj");
        std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        let m = read_mesh(&obj).unwrap();
        assert_eq!(m.triangles.len(), 2, "a quad is two triangles");
        let junk = dir.path().join("j.stl");
        std::fs::write(&junk, b"not a mesh").unwrap();
        assert!(matches!(read_mesh(&junk), Err(MeshError::Unreadable(_))));
        assert!(matches!(
            read_mesh(&dir.path().join("none.stl")),
            Err(MeshError::Unreadable(_))
        ));
    }

    /// A one-triangle COLLADA document in millimetres.
    const DAE: &str = r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="g" name="g"><mesh>
      <source id="p"><float_array id="pa" count="9">0 0 0 100 0 0 0 200 0</float_array>
        <technique_common><accessor source="#pa" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n">
    <instance_geometry url="#g"/>
  </node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"##;

    #[test]
    fn collada_is_read_in_metres() {
        let dir = tempfile::tempdir().unwrap();
        let dae = dir.path().join("t.dae");
        std::fs::write(&dae, DAE).unwrap();
        let m = read_mesh(&dae).unwrap();
        assert_eq!(m.triangles.len(), 1);
        let far = m.vertices.iter().map(|v| v[1]).fold(0.0, f64::max);
        assert!((far - 0.2).abs() < 1e-6, "200 mm is 0.2 m, got {far}");
    }

    #[test]
    fn a_file_over_the_cap_is_refused_unread() {
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.stl");
        let file = std::fs::File::create(&big).unwrap();
        file.set_len(MAX_MESH_FILE_BYTES + 1).unwrap(); // sparse: no disk used
        assert_eq!(
            read_mesh(&big),
            Err(MeshError::TooLarge(MAX_MESH_FILE_BYTES + 1))
        );
    }
}
