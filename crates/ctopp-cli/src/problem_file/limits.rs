//! The `[limits]` table: the library's limits, with the model's where none are given.

#[allow(unused_imports)]
use super::*;

/// The library limits of a `[limits]` section, the model's effort and velocity limits where
/// none are given, and where each came from: `given` (e.g. "problem file") or the `model`
/// label ("robot model", "URDF"). A robot without dynamics gets no torque limits by default
/// (and the library refuses any given). The library's `Problem::validate` checks the values.
pub fn build_limits(
    l: &LimitsSection,
    robot: &dyn Robot,
    model: &str,
    given: &str,
) -> Result<(Limits, Vec<(String, String)>)> {
    let (joints, dof) = (robot.joints(), robot.dof());
    let mut sources = Vec::new();
    let mut limits = match (&l.torque, &l.torque_min, &l.torque_max) {
        (Some(t), None, None) => {
            ctopp::error::check_len("limits.torque", t, dof)?;
            if let Some(i) = t.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                bail!(ctopp::Error::invalid(
                    format!("limits.torque[{i}]"),
                    format!(
                        "a symmetric torque limit must be a finite number > 0, got {}",
                        t[i]
                    )
                ));
            }
            sources.push(("torque".into(), given.into()));
            Limits::symmetric(t)
        }
        (None, Some(lo), Some(hi)) => {
            sources.push(("torque".into(), given.into()));
            Limits {
                torque_min: lo.clone(),
                torque_max: hi.clone(),
                ..Limits::kinematic()
            }
        }
        (None, None, None) if !robot.has_dynamics() => Limits::kinematic(),
        (None, None, None) => {
            sources.push(("torque".into(), model_source(model, "effort")));
            Limits::symmetric(&model_efforts(&joints)?)
        }
        _ => bail!(ctopp::Error::invalid(
            "limits.torque",
            "give either `torque` (symmetric) or both `torque_min` and `torque_max`, not a mix"
        )),
    };
    let velocity = (&l.velocity, &l.velocity_min, &l.velocity_max);
    limits.velocity = joint_range("velocity", velocity)?;
    if limits.velocity.is_some() {
        sources.push(("velocity".into(), given.into()));
    } else if let Some(v) = joints
        .iter()
        .map(|j| j.velocity)
        .collect::<Option<Vec<f64>>>()
    {
        sources.push(("velocity".into(), model_source(model, "velocity")));
        limits.velocity = Some(JointRange::symmetric(&v));
    }
    let acceleration = (&l.acceleration, &l.acceleration_min, &l.acceleration_max);
    limits.acceleration = joint_range("acceleration", acceleration)?;
    if limits.acceleration.is_some() {
        sources.push(("acceleration".into(), given.into()));
    }
    if let Some(line) = &l.torque_speed {
        limits = limits.with_torque_speed(&line.stall, &line.no_load_speed);
        sources.push(("torque_speed".into(), given.into()));
    }
    if let Some(power) = &l.power {
        limits = limits.with_power(power);
        sources.push(("power".into(), given.into()));
    }
    limits.tool = tool_limits(l, given, &mut sources);
    for (key, given_values, slot) in [
        ("jerk", &l.jerk, &mut limits.jerk),
        ("torque_rate", &l.torque_rate, &mut limits.torque_rate),
    ] {
        if let Some(v) = given_values {
            *slot = Some(v.clone());
            sources.push((key.into(), given.into()));
        }
    }
    Ok((limits, sources))
}

/// The values of `key`, `key_min` and `key_max` (each may be absent).
pub(crate) type RangeKeys<'a> = (
    &'a Option<Vec<f64>>,
    &'a Option<Vec<f64>>,
    &'a Option<Vec<f64>>,
);

/// `key = [...]` (symmetric) or `key_min = [...]` with `key_max = [...]`; giving both forms, or
/// one side alone, is an error (the library checks the values).
pub(crate) fn joint_range(
    key: &str,
    (symmetric, min, max): RangeKeys<'_>,
) -> Result<Option<JointRange>> {
    match (symmetric, min, max) {
        (None, None, None) => Ok(None),
        (Some(v), None, None) => Ok(Some(JointRange::symmetric(v))),
        (None, Some(lo), Some(hi)) => Ok(Some(JointRange {
            min: lo.clone(),
            max: hi.clone(),
        })),
        (Some(_), _, _) => bail!(ctopp::Error::invalid(
            format!("limits.{key}"),
            format!(
                "give either `{key}` (symmetric) or `{key}_min` and `{key}_max`, not both forms"
            )
        )),
        (None, lo, _) => {
            let (given, missing) = if lo.is_some() {
                ("min", "max")
            } else {
                ("max", "min")
            };
            bail!(ctopp::Error::invalid(
                format!("limits.{key}_{given}"),
                format!("needs `{key}_{missing}` too (or give the symmetric `{key}`)")
            ))
        }
    }
}

/// `tool_speed` (m/s), `tool_angular_speed` (rad/s), `tool_acceleration` (m/s²): norm bounds on
/// the tool's motion for robots with tool kinematics (checked by the library's validation).
pub(crate) fn tool_limits(
    l: &LimitsSection,
    given: &str,
    sources: &mut Vec<(String, String)>,
) -> ctopp::ToolLimits {
    let tool = ctopp::ToolLimits {
        speed: l.tool_speed,
        angular_speed: l.tool_angular_speed,
        acceleration: l.tool_acceleration,
    };
    for (field, v) in tool.named() {
        if v.is_some() {
            let key = field.trim_start_matches("limits.");
            sources.push((key.into(), given.into()));
        }
    }
    tool
}
