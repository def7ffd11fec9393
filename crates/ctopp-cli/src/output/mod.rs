//! Output files: `trajectory.csv`, `profile.csv`, `summary.json`, `report.html` and the plots,
//! written into a staging folder on the target's file system and moved into place only once all
//! are complete ([`write_all`]); the CSV writers are in [`csv_files`], the summary in
//! [`summary`], the folder's safety (signals, inputs, stale files) in [`folder`].
//!
//! The staging folder is registered so that SIGINT/SIGTERM/SIGHUP remove it
//! ([`folder::install_signal_cleanup`]); no input file is ever overwritten
//! ([`folder::check_inputs_safe`]); files of an earlier run that this run did not write again
//! are removed ([`Written::removed`]).

pub mod csv_files;
pub mod folder;
pub mod summary;

use std::borrow::Cow;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use ctopp::outcome::simulate::SimulationReport;
use ctopp::{JointSeries, Problem, Solution, Trajectory};

use crate::output::csv_files::{
    check_output_size, profile_csv, tracking_csv, write_tool_csv, write_trajectory_csv,
};
use crate::output::folder::{remove_stale, Staging};
use crate::output::summary::Summary;
use crate::plots;

/// Plots draw at most this many samples (a thinned copy of a longer trajectory).
pub const MAX_PLOT_SAMPLES: usize = 20_000;

/// Everything a run writes.
pub struct Outputs<'a> {
    pub problem: &'a Problem,
    pub solution: &'a Solution,
    pub trajectory: &'a Trajectory,
    pub summary: &'a Summary,
    pub plots: bool,
    /// Simulation checks to write (`tracking.csv`, `tracking.svg/png`); empty for none.
    pub simulations: &'a [SimulationReport],
    /// The run's input files, never removed as stale outputs.
    pub inputs: &'a [PathBuf],
}

/// What [`write_all`] did.
pub struct Written {
    /// Files written, in order.
    pub names: Vec<String>,
    /// Files of an earlier run in the folder that this run did not write again (stale plots
    /// after `--no-plots`, `tracking.*` after a `solve`), removed.
    pub removed: Vec<String>,
}

/// Writes all files, `report.html` included, into a staging folder, then moves each into `dir`
/// and removes the outputs of an earlier run that this run did not write.
pub fn write_all(dir: &Path, out: &Outputs<'_>) -> Result<Written> {
    write_all_with(dir, out, true)
}

/// [`write_all`], with `report.html` only when `report` is set (`--no-report`).
pub fn write_all_with(dir: &Path, out: &Outputs<'_>, report: bool) -> Result<Written> {
    check_output_size(out.problem, out.trajectory, out.summary.rate_hz)?;
    let staging = Staging::new(dir)?;
    let stage = staging.path.clone();
    let mut names = Vec::new();
    let mut put = |name: &str, write: &dyn Fn(&mut dyn Write) -> Result<()>| -> Result<()> {
        let path = stage.join(name);
        let file = fs::File::create(&path).with_context(|| format!("writing {name}"))?;
        let mut w = BufWriter::new(file);
        write(&mut w)
            .and_then(|()| Ok(w.flush()?))
            .with_context(|| format!("writing {name}"))?;
        names.push(name.to_string());
        Ok(())
    };
    put("trajectory.csv", &|w| {
        write_trajectory_csv(out.trajectory, out.problem.robot.has_dynamics(), w)
    })?;
    put("profile.csv", &|w| {
        Ok(w.write_all(&profile_csv(out.solution)?)?)
    })?;
    put("summary.json", &|w| {
        Ok(serde_json::to_writer_pretty(w, out.summary)?)
    })?;
    if !out.simulations.is_empty() {
        put("tracking.csv", &|w| {
            Ok(w.write_all(&tracking_csv(out.simulations)?)?)
        })?;
    }
    if let Some(tool) = ctopp::outcome::tool_motion::tool_samples(out.problem, out.trajectory) {
        put("tool.csv", &|w| write_tool_csv(out.trajectory, &tool, w))?;
    }
    if report {
        let shown = thinned(out.trajectory, crate::report::MAX_REPORT_SAMPLES);
        let summary = serde_json::to_value(out.summary)?;
        let input = crate::report::ReportInput {
            problem: out.problem,
            solution: out.solution,
            trajectory: &shown,
            summary: &summary,
        };
        put("report.html", &|w| crate::report::write_report(w, &input))?;
    }
    if out.plots {
        let shown = thinned(out.trajectory, MAX_PLOT_SAMPLES);
        match plots::write_all(&stage, out.problem, out.solution, &shown, out.simulations) {
            Ok(plot_names) => names.extend(plot_names),
            Err(e) => eprintln!("warning: plots skipped ({e}); the data files are complete"),
        }
    }
    staging.commit(dir, &names)?;
    let removed = remove_stale(dir, &names, out.inputs);
    Ok(Written { names, removed })
}

/// The trajectory itself, or every k-th sample (and the last) when it has more than `max`.
fn thinned(tr: &Trajectory, max: usize) -> Cow<'_, Trajectory> {
    if tr.len() <= max {
        return Cow::Borrowed(tr);
    }
    let stride = tr.len().div_ceil(max);
    let mut keep: Vec<usize> = (0..tr.len()).step_by(stride).collect();
    if keep.last() != Some(&(tr.len() - 1)) {
        keep.push(tr.len() - 1);
    }
    let n = tr.dof;
    let pick = |v: &[f64]| keep.iter().map(|&j| v[j]).collect::<Vec<_>>();
    let rows = |v: &JointSeries| {
        let mut out = JointSeries::with_capacity(keep.len(), n);
        keep.iter().for_each(|&j| out.push(v.at(j)));
        out
    };
    Cow::Owned(Trajectory {
        dof: n,
        t: pick(&tr.t),
        s: pick(&tr.s),
        sd: pick(&tr.sd),
        sdd: pick(&tr.sdd),
        sddd: pick(&tr.sddd),
        q: rows(&tr.q),
        qd: rows(&tr.qd),
        qdd: rows(&tr.qdd),
        qddd: rows(&tr.qddd),
        tau: rows(&tr.tau),
        tau_rate: rows(&tr.tau_rate),
    })
}
