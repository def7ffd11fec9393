//! The robot's URDF meshes for the report's 3-D view: each link's `<visual>` geometry (the
//! `<collision>` one where no visual can be read) as one triangle mesh in the link's frame,
//! decimated to a total budget, and a note saying what could not be drawn and why.

pub mod decimate;
pub mod read;
pub mod resolve;
pub mod shapes;
pub mod trimesh;

use std::path::Path;

use ctopp::Robot;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::meshes::decimate::within_budget;
use crate::meshes::read::{read_mesh, MeshError, MAX_MESH_FILE_BYTES};
use crate::meshes::resolve::{resolve, PackageRoots};
use crate::meshes::shapes::{cuboid, cylinder, sphere};
use crate::meshes::trimesh::TriMesh;

/// Most vertices of all meshes together (each animation frame carries them all).
pub const MAX_MESH_VERTICES: usize = 2500;
/// Most triangles of all meshes together (sent once).
pub const MAX_MESH_TRIANGLES: usize = 5000;
/// Most bytes of mesh files read in all (each file is capped too): a URDF naming many large
/// files is drawn in part, with a note.
pub const MAX_TOTAL_MESH_BYTES: u64 = 256 << 20;
/// Most file names listed in the note.
const LISTED: usize = 4;

/// One link's mesh, in its frame.
#[derive(Debug, Clone)]
pub struct LinkMesh {
    /// Index into [`Robot::links`].
    pub link: usize,
    pub name: String,
    pub mesh: TriMesh,
    /// The URDF material's colour as `rgba(…)`, if it has one.
    pub colour: Option<String>,
}

/// The meshes drawn and the report's one-line note on them (`None`: all drawn as they are).
#[derive(Debug, Clone, Default)]
pub struct RobotMeshes {
    pub links: Vec<LinkMesh>,
    pub note: Option<String>,
}

/// What happened to the mesh files, for the note.
#[derive(Default)]
struct Tally {
    files: usize,
    missing: Vec<String>,
    unreadable: Vec<String>,
    too_large: Vec<String>,
    over_total: Vec<String>,
    from_collision: usize,
    /// Bytes of mesh files read so far (visuals and collision fallbacks).
    bytes: u64,
}

/// Why a mesh file gave no mesh.
enum Skip {
    Missing,
    OverTotal,
    File(MeshError),
}

impl Tally {
    /// Counts one visual mesh file: read (`None`) or why not.
    fn record(&mut self, filename: &str, problem: Option<&Skip>) {
        self.files += 1;
        let name = filename.to_string();
        match problem {
            None => {}
            Some(Skip::Missing) => self.missing.push(name),
            Some(Skip::OverTotal) => self.over_total.push(name),
            Some(Skip::File(MeshError::TooLarge(_))) => self.too_large.push(name),
            Some(Skip::File(MeshError::Unreadable(why))) => {
                self.unreadable.push(format!("{filename} ({why})"))
            }
        }
    }

    /// The mesh file at `path`, unless reading it would pass [`MAX_TOTAL_MESH_BYTES`].
    fn read(&mut self, path: &Path) -> Result<TriMesh, Skip> {
        let len = std::fs::metadata(path).map_or(0, |m| m.len());
        if self.bytes.saturating_add(len) > MAX_TOTAL_MESH_BYTES {
            return Err(Skip::OverTotal);
        }
        self.bytes += len;
        read_mesh(path).map_err(Skip::File)
    }

    fn note(&self, decimated: Option<(usize, usize)>) -> Option<String> {
        let list = |v: &[String]| {
            let mut s = v
                .iter()
                .take(LISTED)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ");
            if v.len() > LISTED {
                s.push_str(&format!(", … ({} more)", v.len() - LISTED));
            }
            s
        };
        let mut parts = Vec::new();
        let of = self.files;
        if !self.missing.is_empty() {
            parts.push(format!(
                "{} of {of} files not found: {}",
                self.missing.len(),
                list(&self.missing)
            ));
        }
        if !self.unreadable.is_empty() {
            parts.push(format!(
                "{} of {of} files unreadable: {}",
                self.unreadable.len(),
                list(&self.unreadable)
            ));
        }
        if !self.too_large.is_empty() {
            parts.push(format!(
                "{} of {of} files over {} MiB skipped: {}",
                self.too_large.len(),
                MAX_MESH_FILE_BYTES >> 20,
                list(&self.too_large)
            ));
        }
        if !self.over_total.is_empty() {
            parts.push(format!(
                "{} of {of} files skipped past {} MiB of mesh files in all: {}",
                self.over_total.len(),
                MAX_TOTAL_MESH_BYTES >> 20,
                list(&self.over_total)
            ));
        }
        match self.from_collision {
            0 => {}
            1 => parts.push("1 link drawn from its collision mesh".into()),
            n => parts.push(format!("{n} links drawn from their collision meshes")),
        }
        if let Some((from, to)) = decimated {
            parts.push(format!(
                "decimated from {from} to {to} vertices (at most {MAX_MESH_VERTICES} are drawn)"
            ));
        }
        (!parts.is_empty()).then(|| format!("meshes: {}", parts.join("; ")))
    }
}

/// The robot's meshes, read from the URDF it was loaded from.
pub fn robot_meshes(robot: &dyn Robot) -> RobotMeshes {
    let absent = |why: &str| RobotMeshes {
        links: Vec::new(),
        note: Some(format!(
            "meshes: none ({why}); the links are drawn as segments"
        )),
    };
    if robot.links().is_empty() {
        return absent("the model is not a URDF, it has no mesh files");
    }
    let Some(file) = robot.source_file() else {
        return absent("the URDF was given as text, not as a file");
    };
    let model = match read_urdf(file) {
        Ok(m) => m,
        Err(why) => return absent(&format!("{} cannot be read again: {why}", file.display())),
    };
    let dir = file.parent().unwrap_or(Path::new("."));
    let roots = PackageRoots::from_env();
    let mut tally = Tally::default();
    let mut links = Vec::new();
    for (index, placed) in robot.links().iter().enumerate() {
        let Some(link) = model.links.iter().find(|l| l.name == placed.name) else {
            continue;
        };
        let loaded = link_mesh(link, &model.materials, dir, &roots, &mut tally);
        if let Some((mesh, colour)) = loaded {
            links.push(LinkMesh {
                link: index,
                name: link.name.clone(),
                mesh,
                colour,
            });
        }
    }
    if links.is_empty() && tally.files == 0 {
        return absent("the URDF has no visual or collision geometry");
    }
    let before: usize = links.iter().map(|l| l.mesh.vertices.len()).sum();
    let meshes = within_budget(
        links.iter().map(|l| l.mesh.clone()).collect(),
        MAX_MESH_VERTICES,
        MAX_MESH_TRIANGLES,
    );
    let after: usize = meshes.iter().map(|m| m.vertices.len()).sum();
    for (l, m) in links.iter_mut().zip(meshes) {
        l.mesh = m;
    }
    links.retain(|l| !l.mesh.triangles.is_empty());
    let mut note = tally.note((after < before).then_some((before, after)));
    if links.is_empty() {
        note = Some(format!(
            "{}; the links are drawn as segments",
            note.unwrap_or_else(|| "meshes: none could be drawn".into())
        ));
    }
    RobotMeshes { links, note }
}

/// The URDF model, read through the library's size and nesting caps.
fn read_urdf(file: &Path) -> Result<urdf_rs::Robot, String> {
    let text =
        ctopp::input::read_text(file, ctopp::input::MAX_URDF_BYTES).map_err(|e| e.to_string())?;
    ctopp::model::robot::check_xml_depth(&text).map_err(|e| e.to_string())?;
    urdf_rs::read_from_string(&text).map_err(|e| e.to_string())
}

/// One link's visuals merged into one mesh (placed by their origins), or its collision
/// geometry when no visual could be read; with the first visual's colour.
fn link_mesh(
    link: &urdf_rs::Link,
    materials: &[urdf_rs::Material],
    dir: &Path,
    roots: &PackageRoots,
    tally: &mut Tally,
) -> Option<(TriMesh, Option<String>)> {
    let visuals: Vec<_> = link
        .visual
        .iter()
        .map(|v| (&v.geometry, &v.origin))
        .collect();
    let mut mesh = merged(&visuals, dir, roots, tally, true);
    if mesh.is_none() && !link.collision.is_empty() {
        let collisions: Vec<_> = link
            .collision
            .iter()
            .map(|c| (&c.geometry, &c.origin))
            .collect();
        mesh = merged(&collisions, dir, roots, tally, false);
        if mesh.is_some() {
            tally.from_collision += 1;
        }
    }
    let colour = link
        .visual
        .iter()
        .find_map(|v| colour_of(v.material.as_ref()?, materials));
    mesh.map(|m| (m, colour))
}

/// The geometries placed at their origins and merged; `None` if none could be read. File
/// problems are listed in `tally` when `listed` (the visuals; a collision fallback only
/// counts as drawn).
fn merged(
    parts: &[(&urdf_rs::Geometry, &urdf_rs::Pose)],
    dir: &Path,
    roots: &PackageRoots,
    tally: &mut Tally,
    listed: bool,
) -> Option<TriMesh> {
    let mut out: Option<TriMesh> = None;
    for (geometry, origin) in parts {
        let Some(pose) = pose_of(origin) else {
            continue;
        };
        if let Some(m) = geometry_mesh(geometry, dir, roots, tally, listed) {
            let placed = m.0.placed(m.1, &pose);
            match &mut out {
                Some(o) => o.append(placed),
                None => out = Some(placed),
            }
        }
    }
    out
}

/// A geometry's mesh in its own frame and the scale to apply.
fn geometry_mesh(
    geometry: &urdf_rs::Geometry,
    dir: &Path,
    roots: &PackageRoots,
    tally: &mut Tally,
    listed: bool,
) -> Option<(TriMesh, [f64; 3])> {
    use urdf_rs::Geometry as G;
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite() && *x >= 0.0);
    match geometry {
        G::Box { size } if finite(&size.0) => Some((cuboid(size.0), [1.0; 3])),
        G::Cylinder { radius, length } | G::Capsule { radius, length }
            if finite(&[*radius, *length]) =>
        {
            Some((cylinder(*radius, *length), [1.0; 3]))
        }
        G::Sphere { radius } if finite(&[*radius]) => Some((sphere(*radius), [1.0; 3])),
        G::Mesh { filename, scale } => {
            let scale = scale.map_or([1.0; 3], |s| s.0);
            if !scale.iter().all(|x| x.is_finite()) {
                return None;
            }
            let read = resolve(filename, dir, roots)
                .ok_or(Skip::Missing)
                .and_then(|path| tally.read(&path));
            if listed {
                tally.record(filename, read.as_ref().err());
            }
            read.ok().map(|m| (m, scale))
        }
        _ => None,
    }
}

/// A URDF origin as a pose (`None` when not finite).
fn pose_of(p: &urdf_rs::Pose) -> Option<Isometry3<f64>> {
    let ok = p.xyz.iter().chain(p.rpy.iter()).all(|x| x.is_finite());
    ok.then(|| {
        Isometry3::from_parts(
            Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
            UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
        )
    })
}

/// A material's colour (inline, or by name from the URDF's top-level materials).
fn colour_of(m: &urdf_rs::Material, materials: &[urdf_rs::Material]) -> Option<String> {
    let color = m
        .color
        .as_ref()
        .or_else(|| materials.iter().find(|t| t.name == m.name)?.color.as_ref())?;
    let c = color.rgba.0;
    c.iter().all(|x| x.is_finite()).then(|| {
        let byte = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
        format!("rgb({},{},{})", byte(c[0]), byte(c[1]), byte(c[2]))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_note_counts_each_kind_of_skipped_file() {
        let mut t = Tally::default();
        t.record("a.stl", None);
        t.record("b.dae", Some(&Skip::Missing));
        t.record("c.dae", Some(&Skip::File(MeshError::TooLarge(1 << 30))));
        t.record("d.obj", Some(&Skip::OverTotal));
        t.record(
            "e.stl",
            Some(&Skip::File(MeshError::Unreadable("bad".into()))),
        );
        t.from_collision = 2;
        let note = t.note(Some((9000, 2400))).unwrap();
        for part in [
            "1 of 5 files not found: b.dae",
            "1 of 5 files unreadable: e.stl (bad)",
            "1 of 5 files over 64 MiB skipped: c.dae",
            "1 of 5 files skipped past 256 MiB of mesh files in all: d.obj",
            "2 links drawn from their collision meshes",
            "decimated from 9000 to 2400 vertices",
        ] {
            assert!(note.contains(part), "{part} not in {note}");
        }
        assert_eq!(Tally::default().note(None), None, "all drawn: no note");
    }

    #[test]
    fn reading_stops_at_the_total_budget() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.stl");
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        std::fs::write(&path, crate::meshes::read::binary_stl(&[tri])).unwrap();
        let mut t = Tally::default();
        assert!(t.read(&path).is_ok());
        t.bytes = MAX_TOTAL_MESH_BYTES - 10;
        assert!(matches!(t.read(&path), Err(Skip::OverTotal)));
    }
}
