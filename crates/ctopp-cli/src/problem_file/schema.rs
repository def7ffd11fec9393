//! The problem file's schema: its tables and keys, with their defaults.

#[allow(unused_imports)]
use super::*;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ProblemFile {
    pub(crate) robot: RobotSection,
    pub(crate) path: PathSection,
    #[serde(default)]
    pub(crate) limits: LimitsSection,
    #[serde(default)]
    pub(crate) objective: ObjectiveSection,
    #[serde(default)]
    pub(crate) boundary: BoundarySection,
    #[serde(default)]
    pub(crate) grid: GridSection,
    #[serde(default)]
    pub(crate) solver: SolverSection,
    #[serde(default)]
    pub(crate) guarantee: GuaranteeSection,
    #[serde(default)]
    pub(crate) output: OutputSection,
}

/// `[robot]`. Public with plain fields so that the Python package builds its robots through
/// the same builders ([`build_kinematic`]).
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    pub model: Option<String>,
    pub lengths: Option<[f64; 2]>,
    pub l0: Option<f64>,
    pub masses: Option<[f64; 4]>,
    pub inertias: Option<[f64; 4]>,
    pub gravity: Option<Gravity>,
    pub elbow: Option<f64>,
    pub stroke: Option<[f64; 2]>,
    /// A URDF file, relative to the problem file.
    pub urdf: Option<String>,
    pub base_link: Option<String>,
    pub tip_link: Option<String>,
    pub ignore_damping: Option<bool>,
    /// Viscous friction per joint (N·m·s/rad, N·s/m); for a URDF it replaces `damping`.
    pub viscous: Option<Vec<f64>>,
    /// `model = "kinematic"`: the number of joints, and optionally their names.
    pub joints: Option<i64>,
    pub joint_names: Option<Vec<String>>,
}

/// `gravity`: a magnitude along −z (built-in SCARA) or a vector in the base frame (URDF).
#[derive(Debug, Clone, Copy)]
pub enum Gravity {
    Magnitude(f64),
    Vector([f64; 3]),
}

impl<'de> Deserialize<'de> for Gravity {
    /// A number or an array of exactly three numbers, with a message saying both forms.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visit;
        const FORMS: &str = "a number (m/s² along −z, built-in SCARA) or a vector [x, y, z] of three numbers (URDF robots), e.g. [0, 0, -9.81]";
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Gravity;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(FORMS)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<Gravity, E> {
                Ok(Gravity::Magnitude(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Gravity, E> {
                Ok(Gravity::Magnitude(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Gravity, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                    if v.len() > 3 {
                        break;
                    }
                }
                <[f64; 3]>::try_from(v.as_slice())
                    .map(Gravity::Vector)
                    .map_err(|_| {
                        serde::de::Error::custom(format!(
                            "robot.gravity has {}{} values; give {FORMS}",
                            if v.len() > 3 { "more than " } else { "" },
                            v.len().min(3)
                        ))
                    })
            }
        }
        d.deserialize_any(Visit)
    }
}

/// `[path]`. Public with plain fields so that the Python package builds its paths through the
/// same builders ([`build_tool_path`], [`build_pose_path`], [`spline_from_section`]).
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSection {
    pub kind: String,
    pub center: Option<[f64; 3]>,
    pub u: Option<[f64; 3]>,
    pub v: Option<[f64; 3]>,
    pub yaw: Option<f64>,
    pub start_angle: Option<f64>,
    pub end_angle: Option<f64>,
    pub start: Option<[f64; 3]>,
    pub end: Option<[f64; 3]>,
    pub end_yaw: Option<f64>,
    pub waypoints: Option<Vec<Vec<f64>>>,
    pub knots: Option<Vec<f64>>,
    /// `q'` at each waypoint (`dq/dknot`): a cubic Hermite path; needs `knots`.
    pub velocities: Option<Vec<Vec<f64>>>,
    pub ends: Option<String>,
    /// `"cubic"` (the default, C²) or `"quintic"` (C⁴: `q'''` continuous, so the jerk does not
    /// jump at the knots); not with Hermite `velocities`.
    pub spline: Option<String>,
    pub file: Option<String>,
    pub position_limits: Option<String>,
    /// URDF Cartesian paths (see [`build_pose_path`]).
    pub rpy: Option<[f64; 3]>,
    pub end_rpy: Option<[f64; 3]>,
    pub ik_seed: Option<Vec<f64>>,
    pub task: Option<String>,
}

/// `[limits]`: each limit optional. Public with plain fields so that the Python package builds
/// its keyword limits through [`build_limits`] too.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    pub torque: Option<Vec<f64>>,
    pub torque_min: Option<Vec<f64>>,
    pub torque_max: Option<Vec<f64>>,
    /// Joint velocity: symmetric `velocity`, or the range `velocity_min` ≤ q̇ ≤ `velocity_max`.
    pub velocity: Option<Vec<f64>>,
    pub velocity_min: Option<Vec<f64>>,
    pub velocity_max: Option<Vec<f64>>,
    /// Joint acceleration: symmetric, or the range `acceleration_min` … `acceleration_max`.
    pub acceleration: Option<Vec<f64>>,
    pub acceleration_min: Option<Vec<f64>>,
    pub acceleration_max: Option<Vec<f64>>,
    /// Tool-space limits (see [`tool_limits`]).
    pub tool_speed: Option<f64>,
    pub tool_angular_speed: Option<f64>,
    pub tool_acceleration: Option<f64>,
    /// Motor torque–speed lines: `{ stall = [...], no_load_speed = [...] }`.
    pub torque_speed: Option<TorqueSpeedSection>,
    /// Drive power limits `|τᵢ q̇ᵢ| ≤ Pᵢ` (W).
    pub power: Option<Vec<f64>>,
    /// Joint jerk limits (rad/s³ or m/s³): `s̈` becomes continuous (formulation §8).
    pub jerk: Option<Vec<f64>>,
    /// Joint torque-rate limits (N·m/s or N/s).
    pub torque_rate: Option<Vec<f64>>,
}

/// `[limits] torque_speed`: `|τᵢ| ≤ stallᵢ (1 − |q̇ᵢ|/no_load_speedᵢ)`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueSpeedSection {
    pub stall: Vec<f64>,
    pub no_load_speed: Vec<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ObjectiveSection {
    #[serde(default)]
    pub(crate) energy: f64,
    #[serde(default)]
    pub(crate) torque_variation: f64,
    pub(crate) torque_scale: Option<Vec<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BoundarySection {
    #[serde(default)]
    pub(crate) start_speed: f64,
    #[serde(default)]
    pub(crate) end_speed: f64,
    pub(crate) start_acceleration: Option<f64>,
    pub(crate) end_acceleration: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GridSection {
    #[serde(default = "default_points")]
    pub(crate) points: i64,
    /// The guaranteed mode's refinement never makes the grid larger than this.
    pub(crate) max_points: Option<i64>,
}

impl Default for GridSection {
    fn default() -> Self {
        GridSection {
            points: default_points(),
            max_points: None,
        }
    }
}

pub(crate) fn default_points() -> i64 {
    1001
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GuaranteeSection {
    #[serde(default = "default_true")]
    pub(crate) enabled: bool,
    #[serde(default = "default_tolerance")]
    pub(crate) tolerance: f64,
    #[serde(default = "default_rounds")]
    pub(crate) max_rounds: usize,
}

impl Default for GuaranteeSection {
    fn default() -> Self {
        GuaranteeSection {
            enabled: true,
            tolerance: default_tolerance(),
            max_rounds: default_rounds(),
        }
    }
}

pub(crate) fn default_tolerance() -> f64 {
    1e-3
}

pub(crate) fn default_rounds() -> usize {
    ctopp::LimitGuarantee::default().max_rounds
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SolverSection {
    #[serde(default)]
    pub(crate) name: SolverName,
}

#[derive(Debug, Default, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum SolverName {
    #[default]
    Auto,
    Socp,
    Clarabel,
    Reachability,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct OutputSection {
    #[serde(default = "default_rate")]
    pub(crate) rate_hz: f64,
    #[serde(default = "default_true")]
    pub(crate) plots: bool,
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection {
            rate_hz: default_rate(),
            plots: true,
        }
    }
}

pub(crate) fn default_rate() -> f64 {
    1000.0
}

pub(crate) fn default_true() -> bool {
    true
}
