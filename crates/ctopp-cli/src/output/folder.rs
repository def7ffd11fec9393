//! The output folder's safety: a staging folder registered so that SIGINT/SIGTERM/SIGHUP
//! remove it ([`install_signal_cleanup`]), moved into place only once complete; no input file
//! ever overwritten ([`check_inputs_safe`]); stale outputs of an earlier run removed.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use anyhow::{anyhow, Context, Result};

/// Every file name ctopp writes into an output folder (and the only ones it ever removes).
pub const OUTPUT_NAMES: &[&str] = &[
    "trajectory.csv",
    "profile.csv",
    "summary.json",
    "tracking.csv",
    "tool.csv",
    "joints.svg",
    "joints.png",
    "torques.svg",
    "torques.png",
    "torque_rates.svg",
    "torque_rates.png",
    "phase.svg",
    "phase.png",
    "tool.svg",
    "tool.png",
    "tracking.svg",
    "tracking.png",
    "report.html",
];

/// Fails early, before any solving, if `dir` cannot be created or written.
pub fn check_writable(dir: &Path) -> Result<()> {
    let parent = staging_parent(dir);
    let probe = tempfile::Builder::new()
        .prefix(".ctopp-write-check-")
        .tempfile_in(&parent)
        .map_err(|e| unwritable(dir, &e.kind()))?;
    drop(probe);
    if dir.exists() && !dir.is_dir() {
        return Err(anyhow!(
            "the output path {} exists and is not a folder; choose another with --out",
            dir.display()
        ));
    }
    Ok(())
}

/// Refuses an output folder in which a file ctopp writes is one of the run's inputs (the
/// problem file, the URDF, the path CSV), before anything is solved or written.
pub fn check_inputs_safe(dir: &Path, inputs: &[PathBuf]) -> Result<()> {
    for name in OUTPUT_NAMES {
        let target = dir.join(name);
        if let Some(input) = inputs.iter().find(|i| same_file(i, &target)) {
            return Err(anyhow!(
                "the output folder {} holds the input file {} as `{name}`, which this run would overwrite; choose another folder with --out, or rename the input",
                dir.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

/// True when both paths exist and name the same file (through links, `..` and the like).
fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(x), Ok(y)) if x == y => true,
        _ => same_inode(a, b),
    }
}

#[cfg(unix)]
fn same_inode(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_inode(_: &Path, _: &Path) -> bool {
    false
}

fn unwritable(dir: &Path, e: &dyn std::fmt::Display) -> anyhow::Error {
    anyhow!(
        "cannot write the output folder {}: {e}. Choose a writable location with --out DIR.",
        dir.display()
    )
}

/// The existing folder the staging area goes into: the target itself when it exists (so the
/// final moves never cross a file system, even when the target is a mount point or a link to
/// another device), else the target's nearest existing ancestor.
fn staging_parent(dir: &Path) -> PathBuf {
    if dir.is_dir() {
        return dir.to_path_buf();
    }
    let mut p = dir.parent().map(Path::to_path_buf).unwrap_or_default();
    if p.as_os_str().is_empty() {
        p = PathBuf::from(".");
    }
    while !p.exists() {
        match p.parent() {
            Some(up) if !up.as_os_str().is_empty() => p = up.to_path_buf(),
            _ => return PathBuf::from("."),
        }
    }
    p
}

/// Staging folders that exist right now, removed by the signal handler.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// On SIGINT, SIGTERM or SIGHUP: cancel the solve (`cancel`, so that the library stops at its
/// next check), remove every registered staging folder, say so, and exit with 128 + the
/// signal number. A move into place holds the registry, so the handler waits for it: the
/// target then has either all the new files or none.
pub fn install_signal_cleanup(cancel: &ctopp::Cancel) -> Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .context("installing the signal handler")?;
    let cancel = cancel.clone();
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            cancel.cancel();
            let staged = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
            let mut removed = Vec::new();
            let mut left = Vec::new();
            for dir in staged.iter() {
                match remove_racing_writer(dir) {
                    true => removed.push(dir.display().to_string()),
                    false => left.push(dir.display().to_string()),
                }
            }
            let what = if !left.is_empty() {
                format!("could not remove the unfinished output {}", left.join(", "))
            } else if removed.is_empty() {
                "no unfinished output is left behind".to_string()
            } else {
                format!(
                    "removed the unfinished output {}: nothing is left behind",
                    removed.join(", ")
                )
            };
            let _ = writeln!(
                std::io::stderr(),
                "ctopp: stopped by signal {signal}; {what}"
            );
            std::process::exit(128 + signal);
        }
    });
    Ok(())
}

/// Removes `dir` while the main thread may still be writing into it (a plot): renamed first,
/// so that no file can be created through its old path any more (a file created during a
/// plain `remove_dir_all` made its final `rmdir` fail and stayed behind), then removed,
/// retrying a few times. True when nothing is left.
fn remove_racing_writer(dir: &Path) -> bool {
    let mut doomed = dir.as_os_str().to_owned();
    doomed.push(".removing");
    let doomed = PathBuf::from(doomed);
    let target = match fs::rename(dir, &doomed) {
        Ok(()) => doomed.as_path(),
        Err(_) => dir,
    };
    for _ in 0..100 {
        match fs::remove_dir_all(target) {
            Ok(()) => break,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => break,
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(5)),
        }
    }
    !dir.exists() && !doomed.exists()
}

/// A registered staging folder; dropping it (on an error) removes it.
pub(crate) struct Staging {
    dir: Option<tempfile::TempDir>,
    pub(crate) path: PathBuf,
}

impl Staging {
    pub(crate) fn new(target: &Path) -> Result<Self> {
        let mut registry = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
        let dir = tempfile::Builder::new()
            .prefix(".ctopp-out-")
            .tempdir_in(staging_parent(target))
            .map_err(|e| unwritable(target, &e.kind()))?;
        let path = dir.path().to_path_buf();
        registry.push(path.clone());
        Ok(Staging {
            dir: Some(dir),
            path,
        })
    }

    /// Moves `names` into `target` (holding the registry, see [`install_signal_cleanup`]),
    /// then removes the staging folder.
    pub(crate) fn commit(mut self, target: &Path, names: &[String]) -> Result<()> {
        let mut registry = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
        fs::create_dir_all(target).map_err(|e| unwritable(target, &e))?;
        for name in names {
            move_file(&self.path.join(name), &target.join(name))
                .map_err(|e| unwritable(target, &e))?;
        }
        registry.retain(|p| p != &self.path);
        drop(self.dir.take());
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if let Some(dir) = self.dir.take() {
            let mut registry = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
            registry.retain(|p| p != &self.path);
            drop(dir);
        }
    }
}

/// Renames `from` to `to`, copying (then removing `from`) when they are on different file
/// systems (`EXDEV`).
pub fn move_file(from: &Path, to: &Path) -> std::io::Result<()> {
    match fs::rename(from, to) {
        Err(e) if e.kind() == std::io::ErrorKind::CrossesDevices => {
            fs::copy(from, to)?;
            fs::remove_file(from)
        }
        other => other,
    }
}

/// Removes ctopp's own output names in `dir` that this run did not write (never an input).
pub(crate) fn remove_stale(dir: &Path, written: &[String], inputs: &[PathBuf]) -> Vec<String> {
    OUTPUT_NAMES
        .iter()
        .filter(|name| !written.iter().any(|w| w == *name))
        .filter(|name| {
            let path = dir.join(name);
            path.is_file()
                && !inputs.iter().any(|i| same_file(i, &path))
                && fs::remove_file(&path).is_ok()
        })
        .map(|name| name.to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer creating files as fast as it can while the signal handler removes the folder.
    #[test]
    fn a_folder_being_written_is_removed_whole() {
        for _ in 0..20 {
            let parent = tempfile::tempdir().unwrap();
            let dir = parent.path().join(".ctopp-out-test");
            fs::create_dir(&dir).unwrap();
            let writer = {
                let dir = dir.clone();
                std::thread::spawn(move || {
                    let mut k = 0;
                    while fs::write(dir.join(format!("plot{k}.svg")), b"<svg/>").is_ok() {
                        k += 1;
                    }
                })
            };
            while fs::read_dir(&dir).unwrap().count() < 50 {
                std::thread::yield_now();
            }
            assert!(remove_racing_writer(&dir));
            writer.join().unwrap();
            let left: Vec<_> = fs::read_dir(parent.path()).unwrap().collect();
            assert!(left.is_empty(), "{left:?}");
        }
    }
}
