//! The `[path]` table: joint splines and samples, tool paths and URDF pose paths.

#[allow(unused_imports)]
use super::*;
use ctopp::model::path::SplineKind;

/// A joint-space spline through `waypoints`, or through the samples of a CSV `file`, checked
/// against the robot ([`check_spline`]).
pub(crate) fn build_spline(
    p: &PathSection,
    robot: &dyn Robot,
    base: &Path,
    warnings: &mut Vec<String>,
) -> Result<JointSplinePath> {
    let spline = spline_from_section(p, base)?;
    check_spline(p, &spline, robot, warnings)?;
    Ok(spline)
}

/// The spline of a `kind = "waypoints"` section, before any robot is known: `waypoints` (with
/// `knots`, `ends`, `spline` or Hermite `velocities`) or a CSV `file` relative to `base`.
/// `spline = "quintic"` gives the C⁴ quintic through the same points (natural or clamped ends).
pub fn spline_from_section(p: &PathSection, base: &Path) -> Result<JointSplinePath> {
    refuse_keys_of_other_kinds(
        p,
        &[
            "waypoints",
            "knots",
            "velocities",
            "ends",
            "spline",
            "file",
            "position_limits",
        ],
    )?;
    let ends = SplineEnds::parse(p.ends.as_deref().unwrap_or("natural"))?;
    let kind = SplineKind::parse(p.spline.as_deref().unwrap_or("cubic"))?;
    position_policy(p)?;
    let spline = match (&p.waypoints, &p.file, &p.velocities) {
        (Some(w), None, None) => JointSplinePath::through_kind(w, p.knots.as_deref(), ends, kind)?,
        (Some(w), None, Some(v)) => hermite_spline(p, w, v)?,
        (None, Some(_), Some(_)) => bail!(ctopp::Error::invalid(
            "path.velocities",
            "does not apply to a path file: give `waypoints`, `knots` and `velocities` in the problem file"
        )),
        (None, Some(file), None) => {
            if p.knots.is_some() {
                bail!(ctopp::Error::invalid(
                    "path.knots",
                    "does not apply to a path file: its first column is s"
                ));
            }
            let path = base.join(file);
            let text = ctopp::input::read_text(&path, MAX_PATH_CSV_BYTES)
                .map_err(|e| anyhow!("cannot read the path file {}: {e}", path.display()))?;
            JointSplinePath::from_csv_str_kind(&text, ends, kind)
                .with_context(|| format!("in path file {}", path.display()))?
        }
        _ => bail!(ctopp::Error::invalid(
            "path.waypoints",
            "kind = \"waypoints\" needs either `waypoints = [[...], ...]` or `file = \"path.csv\"`"
        )),
    };
    Ok(spline)
}

/// Checks a spline against the robot (joint count, waypoints and path within the position
/// limits under `position_limits`) and passes on the spline's notes and excursions as warnings.
pub fn check_spline(
    p: &PathSection,
    spline: &JointSplinePath,
    robot: &dyn Robot,
    warnings: &mut Vec<String>,
) -> Result<()> {
    let policy = position_policy(p)?;
    if spline.dof() != robot.dof() {
        bail!(ctopp::Error::invalid(
            "path.waypoints",
            format!(
                "have {} joint values each but the robot has {} joints",
                spline.dof(),
                robot.dof()
            )
        ));
    }
    warnings.extend(spline.notes().iter().cloned());
    let joints = robot.joints();
    let outside = spline.check_waypoints(&joints, policy)?;
    let between = spline.position_violations(&joints);
    warnings.extend(ctopp::model::path::position_limits::summarize(
        &outside, &between,
    ));
    Ok(())
}

/// `velocities` with `waypoints`: a cubic Hermite path, which needs `knots` (the velocities are
/// derivatives with respect to them) and takes no `ends`.
pub(crate) fn hermite_spline(
    p: &PathSection,
    w: &[Vec<f64>],
    v: &[Vec<f64>],
) -> Result<JointSplinePath> {
    if p.spline.as_deref().is_some_and(|s| s != "cubic") {
        bail!(ctopp::Error::invalid(
            "path.spline",
            "does not apply to a Hermite path (`velocities` given), which is a cubic: drop `velocities` for a quintic through the waypoints"
        ));
    }
    if p.ends.is_some() {
        bail!(ctopp::Error::invalid(
            "path.ends",
            "does not apply to a Hermite path (`velocities` given): the velocities fix the ends"
        ));
    }
    let Some(knots) = &p.knots else {
        bail!(ctopp::Error::invalid(
            "path.velocities",
            "needs `knots`: the velocities are dq/dknot, the derivative with respect to the knot parameter (toppra's CubicHermiteSpline(ss, waypoints, velocities))"
        ));
    };
    Ok(JointSplinePath::hermite(w, knots, v)?)
}

/// The tool path (x, y, z, yaw) of a robot with tool kinematics (the SCARA).
pub fn build_tool_path(p: &PathSection) -> Result<Arc<dyn ToolPath>> {
    let yaw = p.yaw.unwrap_or(0.0);
    let need = |v: Option<[f64; 3]>, key: &str| {
        v.ok_or_else(|| {
            ctopp::Error::invalid(
                format!("path.{key}"),
                format!("is required for kind = \"{}\"", p.kind),
            )
        })
    };
    let allowed: &[&str] = match p.kind.as_str() {
        "ellipse" => &["center", "u", "v", "yaw"],
        "arc" => &["center", "u", "v", "yaw", "start_angle", "end_angle"],
        "line" => &["start", "end", "yaw", "end_yaw"],
        other => bail!(ctopp::Error::invalid(
            "path.kind",
            format!("unknown path kind \"{other}\"; use \"ellipse\", \"arc\", \"line\" or \"waypoints\"")
        )),
    };
    refuse_keys_of_other_kinds(p, allowed)?;
    Ok(match p.kind.as_str() {
        "ellipse" => Arc::new(EllipticArc::ellipse(
            need(p.center, "center")?,
            need(p.u, "u")?,
            need(p.v, "v")?,
            yaw,
        )?),
        "arc" => Arc::new(EllipticArc::circle_arc(
            need(p.center, "center")?,
            need(p.u, "u")?,
            need(p.v, "v")?,
            p.start_angle.ok_or_else(|| {
                ctopp::Error::invalid("path.start_angle", "is required for kind = \"arc\"")
            })?,
            p.end_angle.ok_or_else(|| {
                ctopp::Error::invalid("path.end_angle", "is required for kind = \"arc\"")
            })?,
            yaw,
        )?),
        _ => {
            let (start, end) = (need(p.start, "start")?, need(p.end, "end")?);
            let end_yaw = p.end_yaw.unwrap_or(yaw);
            check_line_length(start, end, end_yaw != yaw)?;
            Arc::new(Line::new(start, end, yaw, end_yaw)?)
        }
    })
}

/// A Cartesian path for a URDF arm: the SCARA's geometry keys for the tip origin, the
/// orientation (`rpy`, optionally slerped to `end_rpy`; or `yaw`/`end_yaw` with
/// `task = "position_yaw"`; none with `task = "position"`), `ik_seed` (required: picks the IK
/// branch) and `position_limits`.
pub fn build_pose_path(
    p: &PathSection,
    robot: &UrdfRobot,
    warnings: &mut Vec<String>,
) -> Result<ChainIkPath> {
    let task = p.task.as_deref().map(IkTask::parse).transpose()?;
    let task = IkTask::for_arm(task, robot.dof())?;
    let geometry: &[&str] = match p.kind.as_str() {
        "ellipse" => &["center", "u", "v"],
        "arc" => &["center", "u", "v", "start_angle", "end_angle"],
        "line" => &["start", "end"],
        other => bail!(ctopp::Error::invalid(
            "path.kind",
            format!("unknown path kind \"{other}\"; use \"line\", \"arc\", \"ellipse\" or \"waypoints\"")
        )),
    };
    let orientation_keys: &[&str] = match task {
        IkTask::Pose => &["rpy", "end_rpy"],
        IkTask::PositionYaw => &["yaw", "end_yaw"],
        IkTask::Position => &[],
    };
    let mut allowed = geometry.to_vec();
    allowed.extend(orientation_keys);
    allowed.extend(["ik_seed", "task", "position_limits"]);
    refuse_keys_of_other_kinds(p, &allowed)?;
    let orientation = match task {
        IkTask::Pose => {
            let rpy = p.rpy.ok_or_else(|| {
                ctopp::Error::invalid(
                    "path.rpy",
                    "is required: the tool orientation as URDF roll-pitch-yaw (rad) in the base frame (or set task = \"position\" to leave it free)",
                )
            })?;
            CartesianPath::orientation_from_rpy(rpy, p.end_rpy)?
        }
        IkTask::PositionYaw => {
            let yaw = p.yaw.unwrap_or(0.0);
            ctopp::error::check_finite("path.yaw", &[yaw, p.end_yaw.unwrap_or(yaw)])?;
            Slerp::yaw(yaw, p.end_yaw.unwrap_or(yaw))
        }
        IkTask::Position => Slerp::fixed(ctopp::model::path::rpy_rotation([0.0; 3])),
    };
    let seed = p.ik_seed.clone().ok_or_else(|| {
        ctopp::Error::invalid(
            "path.ik_seed",
            format!("is required for a Cartesian path on a URDF arm: {} joint positions at (or near) the start pose; they pick the IK branch", robot.dof()),
        )
    })?;
    let mut options = ChainIkOptions::new(seed);
    options.task = Some(task);
    options.position_limits = position_policy(p)?;
    let poses = CartesianPath::new(position_curve(p)?, orientation);
    let path = ChainIkPath::new(robot, Arc::new(poses), options)?;
    for e in path.limit_excursions() {
        warnings.push(format!("the path leaves the position limits: {e}"));
    }
    Ok(path)
}

/// The tip-origin curve of a URDF Cartesian path (its yaw unused).
pub fn position_curve(p: &PathSection) -> Result<Arc<dyn ToolPath>> {
    let need = |v: Option<[f64; 3]>, key: &str| {
        v.ok_or_else(|| {
            ctopp::Error::invalid(
                format!("path.{key}"),
                format!("is required for kind = \"{}\"", p.kind),
            )
        })
    };
    let angle = |v: Option<f64>, key: &str| {
        v.ok_or_else(|| {
            ctopp::Error::invalid(format!("path.{key}"), "is required for kind = \"arc\"")
        })
    };
    Ok(match p.kind.as_str() {
        "ellipse" => Arc::new(EllipticArc::ellipse(
            need(p.center, "center")?,
            need(p.u, "u")?,
            need(p.v, "v")?,
            0.0,
        )?),
        "arc" => Arc::new(EllipticArc::circle_arc(
            need(p.center, "center")?,
            need(p.u, "u")?,
            need(p.v, "v")?,
            angle(p.start_angle, "start_angle")?,
            angle(p.end_angle, "end_angle")?,
            0.0,
        )?),
        _ => {
            let (start, end) = (need(p.start, "start")?, need(p.end, "end")?);
            check_line_length(start, end, p.end_rpy.is_some_and(|e| Some(e) != p.rpy))?;
            Arc::new(Line::new(start, end, 0.0, 0.0)?)
        }
    })
}

/// Shortest line ctopp follows without a turn of the tool: 1 nm, far below any robot's
/// repeatability; a shorter one gives joint derivatives so small against the limits that
/// the speeds, and the solver's numbers, overflow (a 1e-11 m line: torques of 1e13 N·m).
const MIN_LINE_M: f64 = 1e-9;

/// Refuses a line shorter than [`MIN_LINE_M`] whose tool does not turn, naming its length.
fn check_line_length(start: [f64; 3], end: [f64; 3], turns: bool) -> Result<()> {
    let length = start
        .iter()
        .zip(&end)
        .map(|(a, b)| (b - a).powi(2))
        .sum::<f64>()
        .sqrt();
    if turns || length == 0.0 || length >= MIN_LINE_M {
        // (A zero length is the library's own "no length" error.)
        return Ok(());
    }
    bail!(ctopp::Error::invalid(
        "path.end",
        format!(
            "is {length:.1e} m from path.start: a line shorter than {MIN_LINE_M:e} m is below any robot's repeatability and too short for the solver's numbers; make it longer, or give no motion"
        ),
    ))
}

/// `position_limits`: `"error"` (default) or `"warn"`.
pub fn position_policy(p: &PathSection) -> Result<LimitPolicy> {
    match p.position_limits.as_deref().unwrap_or("error") {
        "error" => Ok(LimitPolicy::Error),
        "warn" => Ok(LimitPolicy::Warn),
        other => bail!(ctopp::Error::invalid(
            "path.position_limits",
            format!("must be \"error\" or \"warn\", got \"{other}\"")
        )),
    }
}

pub(crate) fn refuse_keys_of_other_kinds(p: &PathSection, allowed: &[&str]) -> Result<()> {
    let present = [
        ("center", p.center.is_some()),
        ("u", p.u.is_some()),
        ("v", p.v.is_some()),
        ("start_angle", p.start_angle.is_some()),
        ("end_angle", p.end_angle.is_some()),
        ("start", p.start.is_some()),
        ("end", p.end.is_some()),
        ("end_yaw", p.end_yaw.is_some()),
        ("yaw", p.yaw.is_some()),
        ("waypoints", p.waypoints.is_some()),
        ("knots", p.knots.is_some()),
        ("velocities", p.velocities.is_some()),
        ("ends", p.ends.is_some()),
        ("spline", p.spline.is_some()),
        ("file", p.file.is_some()),
        ("position_limits", p.position_limits.is_some()),
        ("rpy", p.rpy.is_some()),
        ("end_rpy", p.end_rpy.is_some()),
        ("ik_seed", p.ik_seed.is_some()),
        ("task", p.task.is_some()),
    ];
    for (key, is_set) in present {
        if is_set && !allowed.contains(&key) {
            bail!(ctopp::Error::invalid(
                format!("path.{key}"),
                format!(
                    "does not apply to kind = \"{}\" (its keys are: {})",
                    p.kind,
                    allowed.join(", ")
                )
            ));
        }
    }
    Ok(())
}
