//! Tool paths in position + yaw: the built-in ellipse, circle arc and line.

use std::f64::consts::PI;

use nalgebra::{Vector3, Vector4};

use crate::error::{check_finite, Error, Result};

/// Tool pose `(x, y, z, yaw)` and its first two `s`-derivatives at one `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolSample {
    /// `(x, y, z, yaw)`.
    pub pose: Vector4<f64>,
    /// `d pose / ds`.
    pub d: Vector4<f64>,
    /// `d² pose / ds²`.
    pub dd: Vector4<f64>,
}

/// A Cartesian tool path: position and yaw as functions of `s ∈ [0, 1]`.
pub trait ToolPath: Send + Sync {
    /// Pose and derivatives at `s`.
    fn sample(&self, s: f64) -> ToolSample;

    /// `d³ pose / ds³` at `s`, for jerk and torque-rate limits; `None` (the default) for a
    /// tool path that does not give it.
    fn third_derivative(&self, s: f64) -> Option<Vector4<f64>> {
        let _ = s;
        None
    }
}

/// `p(θ) = center + u cos θ + v sin θ`, `θ = θ₀ + (θ₁ − θ₀) s`, at constant yaw: a full ellipse
/// (θ from 0 to 2π) or an arc of a circle or ellipse.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipticArc {
    center: Vector3<f64>,
    u: Vector3<f64>,
    v: Vector3<f64>,
    start_angle: f64,
    end_angle: f64,
    yaw: f64,
}

impl EllipticArc {
    /// The full ellipse `center + u cos 2πs + v sin 2πs`; `u` and `v` must be independent.
    pub fn ellipse(center: [f64; 3], u: [f64; 3], v: [f64; 3], yaw: f64) -> Result<Self> {
        Self::checked(center, u, v, 0.0, 2.0 * PI, yaw, "path")
    }

    /// A circle arc: `u`, `v` orthogonal of equal length (the radius), from `start_angle` to
    /// `end_angle` (radians, measured from `u` towards `v`).
    pub fn circle_arc(
        center: [f64; 3],
        u: [f64; 3],
        v: [f64; 3],
        start_angle: f64,
        end_angle: f64,
        yaw: f64,
    ) -> Result<Self> {
        let arc = Self::checked(center, u, v, start_angle, end_angle, yaw, "path")?;
        let (ru, rv) = (arc.u.norm(), arc.v.norm());
        if (ru - rv).abs() > 1e-9 * ru.max(rv) {
            return Err(Error::invalid(
                "path.v",
                format!("a circle arc needs |u| = |v| (the radius); got |u| = {ru}, |v| = {rv} — use kind = \"ellipse\" for unequal axes"),
            ));
        }
        if arc.u.dot(&arc.v).abs() > 1e-9 * ru * rv {
            return Err(Error::invalid(
                "path.v",
                "a circle arc needs u and v orthogonal",
            ));
        }
        if (end_angle - start_angle).abs() < 1e-12 {
            return Err(Error::invalid(
                "path.end_angle",
                "must differ from start_angle: the arc has no length",
            ));
        }
        Ok(arc)
    }

    fn checked(
        center: [f64; 3],
        u: [f64; 3],
        v: [f64; 3],
        start_angle: f64,
        end_angle: f64,
        yaw: f64,
        prefix: &str,
    ) -> Result<Self> {
        check_finite(&format!("{prefix}.center"), &center)?;
        check_finite(&format!("{prefix}.u"), &u)?;
        check_finite(&format!("{prefix}.v"), &v)?;
        check_finite(&format!("{prefix}.start_angle"), &[start_angle])?;
        check_finite(&format!("{prefix}.end_angle"), &[end_angle])?;
        check_finite(&format!("{prefix}.yaw"), &[yaw])?;
        let (u, v) = (Vector3::from(u), Vector3::from(v));
        for (name, w) in [("u", &u), ("v", &v)] {
            if w.norm() == 0.0 {
                return Err(Error::invalid(
                    format!("{prefix}.{name}"),
                    "is zero: u and v are the semi-axes of the curve (from its center to the points at angles 0 and π/2), both non-zero",
                ));
            }
        }
        // Parallel whatever their size (a small arc is not a degenerate one): the sine of the
        // angle between u and v.
        let sine = u.cross(&v).norm() / (u.norm() * v.norm());
        if sine <= 1e-9 {
            return Err(Error::invalid(
                format!("{prefix}.u"),
                format!("u and v are parallel (the sine of their angle is {sine:.1e}): they must span the plane of the curve"),
            ));
        }
        Ok(EllipticArc {
            center: Vector3::from(center),
            u,
            v,
            start_angle,
            end_angle,
            yaw,
        })
    }
}

impl ToolPath for EllipticArc {
    fn sample(&self, s: f64) -> ToolSample {
        let span = self.end_angle - self.start_angle;
        let (sin, cos) = (self.start_angle + span * s).sin_cos();
        let radial = self.u * cos + self.v * sin;
        let p = self.center + radial;
        let dp = (self.v * cos - self.u * sin) * span;
        let ddp = -radial * (span * span);
        ToolSample {
            pose: Vector4::new(p.x, p.y, p.z, self.yaw),
            d: Vector4::new(dp.x, dp.y, dp.z, 0.0),
            dd: Vector4::new(ddp.x, ddp.y, ddp.z, 0.0),
        }
    }

    /// `p''' = (u sin θ − v cos θ) (θ₁ − θ₀)³` at constant yaw.
    fn third_derivative(&self, s: f64) -> Option<Vector4<f64>> {
        let span = self.end_angle - self.start_angle;
        let (sin, cos) = (self.start_angle + span * s).sin_cos();
        let p = (self.u * sin - self.v * cos) * span.powi(3);
        Some(Vector4::new(p.x, p.y, p.z, 0.0))
    }
}

/// A straight segment between two poses, position and yaw linear in `s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    start: Vector4<f64>,
    end: Vector4<f64>,
}

impl Line {
    /// The segment from `(start, start_yaw)` to `(end, end_yaw)`.
    pub fn new(start: [f64; 3], end: [f64; 3], start_yaw: f64, end_yaw: f64) -> Result<Self> {
        check_finite("path.start", &start)?;
        check_finite("path.end", &end)?;
        check_finite("path.yaw", &[start_yaw, end_yaw])?;
        let a = Vector4::new(start[0], start[1], start[2], start_yaw);
        let b = Vector4::new(end[0], end[1], end[2], end_yaw);
        if (b - a).norm() < 1e-12 {
            return Err(Error::invalid(
                "path.end",
                "equals path.start: the line has no length",
            ));
        }
        Ok(Line { start: a, end: b })
    }
}

impl ToolPath for Line {
    fn sample(&self, s: f64) -> ToolSample {
        let d = self.end - self.start;
        ToolSample {
            pose: self.start + d * s,
            d,
            dd: Vector4::zeros(),
        }
    }

    fn third_derivative(&self, _s: f64) -> Option<Vector4<f64>> {
        Some(Vector4::zeros())
    }
}
