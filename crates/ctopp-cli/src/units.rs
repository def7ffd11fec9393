//! Units of joint quantities from the joint's type (rad, N·m for a revolute joint; m, N for a
//! prismatic one), and tick numbers written without a negative zero.

use ctopp::model::robot::{JointInfo, JointKind};

/// A joint-space quantity: what the plots and the report label with a unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Position,
    Velocity,
    Acceleration,
    Jerk,
    Effort,
    EffortRate,
}

/// The unit of `quantity` for a joint of `kind`.
pub fn unit(kind: JointKind, quantity: Quantity) -> &'static str {
    let revolute = kind == JointKind::Revolute;
    match (quantity, revolute) {
        (Quantity::Position, true) => "rad",
        (Quantity::Position, false) => "m",
        (Quantity::Velocity, true) => "rad/s",
        (Quantity::Velocity, false) => "m/s",
        (Quantity::Acceleration, true) => "rad/s²",
        (Quantity::Acceleration, false) => "m/s²",
        (Quantity::Jerk, true) => "rad/s³",
        (Quantity::Jerk, false) => "m/s³",
        (Quantity::Effort, true) => "N·m",
        (Quantity::Effort, false) => "N",
        (Quantity::EffortRate, true) => "N·m/s",
        (Quantity::EffortRate, false) => "N/s",
    }
}

/// The axis unit for several joints: the one unit when they agree, else both (in joint order)
/// joined by "or"
/// (each curve's label then carries its own).
pub fn axis_unit(joints: &[JointInfo], quantity: Quantity) -> String {
    let mut units: Vec<&str> = Vec::new();
    for j in joints {
        let u = unit(j.kind, quantity);
        if !units.contains(&u) {
            units.push(u);
        }
    }
    units.join(" or ")
}

/// `name (unit)`: a curve's label when its panel mixes joint types.
pub fn labelled(joint: &JointInfo, quantity: Quantity) -> String {
    format!("{} ({})", joint.name, unit(joint.kind, quantity))
}

/// A tick number: at most `digits` decimals, trailing zeros dropped, and never `-0`.
pub fn tick(v: f64, digits: usize) -> String {
    let text = format!("{v:.digits$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    match text.as_str() {
        "-0" => "0".to_string(),
        _ => text,
    }
}

/// Decimals enough to tell apart ticks about `step` apart.
pub fn tick_digits(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 2;
    }
    (-step.log10().floor()).clamp(0.0, 9.0) as usize + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_no_negative_zero() {
        assert_eq!(tick(-0.0, 1), "0");
        assert_eq!(tick(-0.00001, 2), "0");
        assert_eq!(tick(-0.5, 2), "-0.5");
        assert_eq!(tick(2.0, 3), "2");
        assert_eq!(tick(-12.25, 1), "-12.2");
        assert_eq!(tick(100.0, 0), "100");
    }

    #[test]
    fn units_follow_the_joint_type() {
        let joint = |kind| JointInfo {
            name: "j".into(),
            kind,
            position: None,
            effort: None,
            velocity: None,
        };
        let (r, p) = (joint(JointKind::Revolute), joint(JointKind::Prismatic));
        assert_eq!(unit(r.kind, Quantity::Effort), "N·m");
        assert_eq!(unit(p.kind, Quantity::Effort), "N");
        assert_eq!(
            axis_unit(&[r.clone(), r.clone()], Quantity::Velocity),
            "rad/s"
        );
        assert_eq!(
            axis_unit(&[r, p.clone()], Quantity::Velocity),
            "rad/s or m/s"
        );
        assert_eq!(labelled(&p, Quantity::Position), "j (m)");
    }
}
