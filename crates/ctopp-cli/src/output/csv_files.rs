//! The CSV files: `trajectory.csv`, `tool.csv`, `profile.csv` and `tracking.csv`, each
//! number in its shortest round-trip form, streamed where the file can be large.

use std::io::Write;

use anyhow::{anyhow, Result};
use ctopp::outcome::simulate::SimulationReport;
use ctopp::{JointSeries, Problem, Solution, Trajectory};

/// `t,joint_error_open_loop,joint_error_closed_loop[,tool_error_...]` at the record times.
pub fn tracking_csv(sims: &[SimulationReport]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let names = ["open_loop", "closed_loop"];
    let tool = sims.iter().all(|s| s.tool_error.is_some());
    let mut header = vec!["t".to_string()];
    header.extend(
        names
            .iter()
            .take(sims.len())
            .map(|n| format!("joint_error_{n}")),
    );
    if tool {
        header.extend(
            names
                .iter()
                .take(sims.len())
                .map(|n| format!("tool_error_{n}")),
        );
    }
    w.write_record(&header)?;
    let rows = sims.iter().map(|s| s.t.len()).min().unwrap_or(0);
    for j in 0..rows {
        let mut row = vec![sims[0].t[j].to_string()];
        row.extend(sims.iter().map(|s| s.joint_error[j].to_string()));
        if tool {
            row.extend(
                sims.iter()
                    .filter_map(|s| s.tool_error.as_ref())
                    .map(|e| e[j].to_string()),
            );
        }
        w.write_record(&row)?;
    }
    w.into_inner()
        .map_err(|e| anyhow!("writing tracking.csv: {e}"))
}

/// `t,s,sd,sdd,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,qddd1..qdddn,taud1..taudn` (jerk and
/// torque rate last), one row per sample; without the `tau` and `taud` columns when `torques`
/// is false (a robot without dynamics knows no torques).
pub fn trajectory_csv(tr: &Trajectory, torques: bool) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    write_trajectory_csv(tr, torques, &mut bytes)?;
    Ok(bytes)
}

/// [`trajectory_csv`] streamed into `to` (the file can be far larger than the samples).
pub fn write_trajectory_csv(tr: &Trajectory, torques: bool, to: impl Write) -> Result<()> {
    let n = tr.dof;
    let mut w = csv::Writer::from_writer(to);
    let mut header: Vec<String> = ["t", "s", "sd", "sdd"].map(String::from).to_vec();
    let mut columns: Vec<(&str, &JointSeries)> =
        vec![("q", &tr.q), ("qd", &tr.qd), ("qdd", &tr.qdd)];
    if torques {
        columns.push(("tau", &tr.tau));
    }
    columns.push(("qddd", &tr.qddd));
    if torques {
        columns.push(("taud", &tr.tau_rate));
    }
    for (prefix, _) in &columns {
        header.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    w.write_record(&header)?;
    let mut row = Row::default();
    for j in 0..tr.len() {
        row.clear();
        row.extend([tr.t[j], tr.s[j], tr.sd[j], tr.sdd[j]]);
        for (_, values) in &columns {
            row.extend(values.at(j).iter().copied());
        }
        w.write_record(row.fields())?;
    }
    w.flush()?;
    Ok(())
}

/// One CSV row of numbers, each in its shortest round-trip form (at most 24 characters:
/// `ctopp::solver::budget::CSV_NUMBER_BYTES` counts on it), without an allocation per value.
#[derive(Default)]
struct Row {
    text: String,
    ends: Vec<usize>,
}

impl Row {
    fn clear(&mut self) {
        self.text.clear();
        self.ends.clear();
    }

    fn extend(&mut self, values: impl IntoIterator<Item = f64>) {
        let mut buffer = ryu::Buffer::new();
        for v in values {
            // ryu writes NaN and ±inf as "NaN", "inf", "-inf" (as `Display` did).
            self.text.push_str(buffer.format(v));
            self.ends.push(self.text.len());
        }
    }

    fn fields(&self) -> impl Iterator<Item = &str> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts.zip(&self.ends).map(|(a, &b)| &self.text[a..b])
    }
}

/// True when the robot reports the tool's motion, so that `tool.csv` is written.
fn has_tool(problem: &Problem, tr: &Trajectory) -> bool {
    !tr.is_empty()
        && problem
            .robot
            .tool_motion(tr.q.at(0), tr.qd.at(0), tr.qdd.at(0))
            .is_some()
}

/// Refuses a trajectory whose CSV files would exceed the output budget, before anything is
/// written (`ctopp::solver::budget::check_output_size`).
pub fn check_output_size(problem: &Problem, tr: &Trajectory, rate_hz: f64) -> Result<()> {
    let duration = tr.t.last().copied().unwrap_or(0.0);
    ctopp::solver::budget::check_output_size(
        tr.len(),
        tr.dof,
        has_tool(problem, tr),
        duration,
        rate_hz,
    )?;
    Ok(())
}

/// `t,x,y,z,qw,qx,qy,qz,speed,angular_speed,acceleration`: the tip pose (base frame, unit
/// quaternion) and its linear speed, angular speed and linear acceleration magnitude.
pub fn tool_csv(
    tr: &Trajectory,
    tool: &[ctopp::outcome::tool_motion::ToolRecord],
) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    write_tool_csv(tr, tool, &mut bytes)?;
    Ok(bytes)
}

/// [`tool_csv`] streamed into `to`.
pub fn write_tool_csv(
    tr: &Trajectory,
    tool: &[ctopp::outcome::tool_motion::ToolRecord],
    to: impl Write,
) -> Result<()> {
    let mut w = csv::Writer::from_writer(to);
    w.write_record([
        "t",
        "x",
        "y",
        "z",
        "qw",
        "qx",
        "qy",
        "qz",
        "speed",
        "angular_speed",
        "acceleration",
    ])?;
    let mut row = Row::default();
    for (t, r) in tr.t.iter().zip(tool) {
        row.clear();
        row.extend(
            [*t].into_iter()
                .chain(r.position)
                .chain(r.quaternion)
                .chain([r.speed, r.angular_speed, r.acceleration]),
        );
        w.write_record(row.fields())?;
    }
    w.flush()?;
    Ok(())
}

/// `k,s,t,b,sd,a`: grid points with `b = ṡ²`, and `a = s̈` on the interval that starts there
/// (empty on the last point).
pub fn profile_csv(solution: &Solution) -> Result<Vec<u8>> {
    let p = solution.profile();
    let times = p.times()?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["k", "s", "t", "b", "sd", "a"])?;
    for (k, t) in times.iter().enumerate() {
        let a = p.a().get(k).map(|a| a.to_string()).unwrap_or_default();
        w.write_record([
            k.to_string(),
            p.s()[k].to_string(),
            t.to_string(),
            p.b()[k].to_string(),
            p.b()[k].sqrt().to_string(),
            a,
        ])?;
    }
    w.into_inner()
        .map_err(|e| anyhow!("writing profile.csv: {e}"))
}
