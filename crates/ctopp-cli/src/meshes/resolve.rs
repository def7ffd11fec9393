//! Where a URDF's `<mesh filename=…>` is on disk: `package://PKG/rel` (a folder named PKG
//! above the URDF's folder, or in `ROS_PACKAGE_PATH` / `AMENT_PREFIX_PATH`'s `share/`),
//! `file://` and paths relative to the URDF's folder.

use std::path::{Path, PathBuf};

/// Most folders walked up from the URDF's folder looking for a package.
const MAX_ANCESTORS: usize = 32;
/// Most entries of each search-path variable looked at.
const MAX_PATH_ENTRIES: usize = 64;

/// Folders that may hold ROS packages, from the environment.
#[derive(Debug, Clone, Default)]
pub struct PackageRoots {
    /// `ROS_PACKAGE_PATH` entries: each is a package or holds packages.
    pub ros: Vec<PathBuf>,
    /// `AMENT_PREFIX_PATH` entries: packages under `PREFIX/share/`.
    pub ament: Vec<PathBuf>,
}

impl PackageRoots {
    /// The roots named by `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`.
    pub fn from_env() -> Self {
        let split = |name: &str| -> Vec<PathBuf> {
            std::env::var_os(name)
                .map(|v| {
                    std::env::split_paths(&v)
                        .filter(|p| !p.as_os_str().is_empty())
                        .take(MAX_PATH_ENTRIES)
                        .collect()
                })
                .unwrap_or_default()
        };
        PackageRoots {
            ros: split("ROS_PACKAGE_PATH"),
            ament: split("AMENT_PREFIX_PATH"),
        }
    }
}

/// The file `uri` names, seen from the URDF in `urdf_dir`; `None` when it does not exist.
pub fn resolve(uri: &str, urdf_dir: &Path, roots: &PackageRoots) -> Option<PathBuf> {
    if let Some(rest) = uri.strip_prefix("package://") {
        let (package, rel) = rest.split_once('/')?;
        return package_dirs(package, urdf_dir, roots)
            .map(|dir| dir.join(rel))
            .find(|p| p.is_file());
    }
    let path = match uri.strip_prefix("file://") {
        Some(rest) => PathBuf::from(rest),
        None => PathBuf::from(uri),
    };
    let path = if path.is_absolute() {
        path
    } else {
        urdf_dir.join(path)
    };
    path.is_file().then_some(path)
}

/// Candidate folders of `package`, nearest first: `A/package` or `A` itself (named `package`)
/// for each ancestor `A` of the URDF's folder, then the environment's roots.
fn package_dirs<'a>(
    package: &'a str,
    urdf_dir: &'a Path,
    roots: &'a PackageRoots,
) -> impl Iterator<Item = PathBuf> + 'a {
    let named = move |dir: &Path| dir.file_name().is_some_and(|n| n == package);
    let up = urdf_dir.ancestors().take(MAX_ANCESTORS).flat_map(move |a| {
        let own = named(a).then(|| a.to_path_buf());
        own.into_iter().chain([a.join(package)])
    });
    let ros = roots.ros.iter().flat_map(move |r| {
        let own = named(r).then(|| r.clone());
        own.into_iter().chain([r.join(package)])
    });
    let ament = roots
        .ament
        .iter()
        .map(move |p| p.join("share").join(package));
    up.chain(ros).chain(ament)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_file_and_relative_uris_resolve() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        let urdf_dir = root.join("ws/src/arm_description/urdf");
        let meshes = root.join("ws/src/arm_description/meshes");
        std::fs::create_dir_all(&urdf_dir).unwrap();
        std::fs::create_dir_all(&meshes).unwrap();
        std::fs::write(meshes.join("a.stl"), b"x").unwrap();
        let none = PackageRoots::default();
        let want = meshes.join("a.stl").canonicalize().unwrap();
        let got = |uri: &str, roots: &PackageRoots| {
            resolve(uri, &urdf_dir, roots).map(|p| p.canonicalize().unwrap())
        };
        assert_eq!(
            got("package://arm_description/meshes/a.stl", &none),
            Some(want.clone())
        );
        assert_eq!(got("../meshes/a.stl", &none), Some(want.clone()));
        let abs = format!("file://{}", want.display());
        assert_eq!(got(&abs, &none), Some(want.clone()));
        assert_eq!(got("package://other_pkg/meshes/a.stl", &none), None);
        assert_eq!(got("../meshes/missing.stl", &none), None);
        // a package elsewhere, found through the environment's roots
        let share = root.join("install/share/other_pkg");
        std::fs::create_dir_all(&share).unwrap();
        std::fs::write(share.join("b.dae"), b"x").unwrap();
        let ament = PackageRoots {
            ros: vec![],
            ament: vec![root.join("install")],
        };
        assert_eq!(
            got("package://other_pkg/b.dae", &ament),
            Some(share.join("b.dae").canonicalize().unwrap())
        );
        let ros = PackageRoots {
            ros: vec![root.join("install/share")],
            ament: vec![],
        };
        assert_eq!(
            got("package://other_pkg/b.dae", &ros),
            Some(share.join("b.dae").canonicalize().unwrap())
        );
    }
}
