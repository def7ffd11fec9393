//! Path samples: the one pass over the grid that evaluates the path and the robot model.
//!
//! Notation of SPEC §1–2: `b = ṡ²`, `a = s̈`; `m`, `c`, `g` are the path coefficients of
//! `τ = m a + c b + g`. Torque and acceleration limits live at the midpoints `s_{k+½}`,
//! velocity limits at the grid points `s_k`.

use crate::error::Result;
use crate::path::JointPath;
use crate::problem::Grid;
use crate::robot::{viscous_path_coefficient, PathCoefficients, Robot};

/// Path and model data at the grid points and midpoints, stored row-major (`dof` per point).
#[derive(Debug, Clone)]
pub struct PathSamples {
    pub dof: usize,
    /// Grid points `s_k`, k = 0 … N.
    pub s: Vec<f64>,
    /// `q'` at the grid points.
    pub dq: Vec<f64>,
    /// `q` at the grid points.
    pub q: Vec<f64>,
    /// `q''` at the grid points.
    pub ddq: Vec<f64>,
    /// Midpoints `s_{k+½}`, k = 0 … N−1.
    pub s_mid: Vec<f64>,
    /// `q'` and `q''` at the midpoints.
    pub mid_dq: Vec<f64>,
    pub mid_ddq: Vec<f64>,
    /// Path coefficients at the midpoints.
    pub m: Vec<f64>,
    pub c: Vec<f64>,
    pub g: Vec<f64>,
    /// Viscous coefficient `d = D q'` at the midpoints (`τ` gains `d ṡ`), for robots with
    /// viscous friction.
    pub d: Option<Vec<f64>>,
}

impl PathSamples {
    /// Evaluates `path` and `robot` once at every grid point and midpoint.
    pub fn evaluate(robot: &dyn Robot, path: &dyn JointPath, grid: &Grid) -> Result<Self> {
        let n = robot.dof();
        let s = grid.points().to_vec();
        let s_mid: Vec<f64> = s.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let (np, nm) = (s.len(), s_mid.len());
        let mut out = PathSamples {
            dof: n,
            q: vec![0.0; np * n],
            dq: vec![0.0; np * n],
            ddq: vec![0.0; np * n],
            mid_dq: vec![0.0; nm * n],
            mid_ddq: vec![0.0; nm * n],
            m: vec![0.0; nm * n],
            c: vec![0.0; nm * n],
            g: vec![0.0; nm * n],
            d: robot.viscous_friction().map(|_| vec![0.0; nm * n]),
            s,
            s_mid,
        };
        let mut q = vec![0.0; n];
        for k in 0..np {
            let r = k * n..(k + 1) * n;
            path.eval(
                out.s[k],
                &mut out.q[r.clone()],
                &mut out.dq[r.clone()],
                &mut out.ddq[r],
            )?;
        }
        for k in 0..nm {
            let r = k * n..(k + 1) * n;
            path.eval(
                out.s_mid[k],
                &mut q,
                &mut out.mid_dq[r.clone()],
                &mut out.mid_ddq[r.clone()],
            )?;
            robot.path_coefficients(
                &q,
                &out.mid_dq[r.clone()],
                &out.mid_ddq[r.clone()],
                &mut PathCoefficients {
                    m: &mut out.m[r.clone()],
                    c: &mut out.c[r.clone()],
                    g: &mut out.g[r.clone()],
                },
            );
            if let Some(d) = out.d.as_mut() {
                viscous_path_coefficient(robot, &out.mid_dq[r.clone()], &mut d[r]);
            }
        }
        Ok(out)
    }

    /// Number of intervals N.
    pub fn intervals(&self) -> usize {
        self.s_mid.len()
    }

    /// Interval widths `Δs_k`.
    pub fn ds(&self) -> Vec<f64> {
        self.s.windows(2).map(|w| w[1] - w[0]).collect()
    }

    /// Joint-vector view of a row-major array at point `k`.
    pub fn at<'a>(&self, values: &'a [f64], k: usize) -> &'a [f64] {
        &values[k * self.dof..(k + 1) * self.dof]
    }
}
