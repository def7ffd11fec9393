//! Path samples: the one pass over the grid that evaluates the path and the robot model.
//!
//! Notation of formulation §1–2: `b = ṡ²`, `a = s̈`; `m`, `c`, `g` are the path coefficients of
//! `τ = m a + c b + g`. Torque and acceleration limits live at the midpoints `s_{k+½}`,
//! velocity limits at the grid points `s_k`.

use crate::error::Result;
use crate::model::grid::Grid;
use crate::model::path::JointPath;
use crate::model::robot::{viscous_path_coefficient, PathCoefficients, Robot};
use crate::series::JointSeries;

/// Path and model data at the grid points and midpoints.
#[derive(Debug, Clone)]
pub struct PathSamples {
    /// Number of joints.
    pub dof: usize,
    /// Grid points `s_k`, k = 0 … N.
    pub s: Vec<f64>,
    /// `q` at the grid points.
    pub q: JointSeries,
    /// `q'` at the grid points.
    pub dq: JointSeries,
    /// `q''` at the grid points.
    pub ddq: JointSeries,
    /// Midpoints `s_{k+½}`, k = 0 … N−1.
    pub s_mid: Vec<f64>,
    /// `q` at the midpoints.
    pub mid_q: JointSeries,
    /// `q'` at the midpoints.
    pub mid_dq: JointSeries,
    /// `q''` at the midpoints.
    pub mid_ddq: JointSeries,
    /// Path coefficient `m` (of `s̈`) at the midpoints.
    pub m: JointSeries,
    /// Path coefficient `c` (of `ṡ²`) at the midpoints.
    pub c: JointSeries,
    /// Path coefficient `g` (speed-independent load: gravity, Coulomb friction) at the midpoints.
    pub g: JointSeries,
    /// Viscous coefficient `d = D q'` (of `ṡ`) at the midpoints, for robots with viscous
    /// friction: `τ = m s̈ + c ṡ² + g + d ṡ`.
    pub d: Option<JointSeries>,
    /// Grid points where the path from below differs from [`PathSamples::dq`]/[`PathSamples::ddq`]
    /// (a Hermite knot, where `q''` jumps), in order of k: the interval ending there sees these.
    pub before: Vec<PointBelow>,
}

/// `q'` and `q''` from below (`s⁻`) at grid point `k`, where they differ from `s⁺`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointBelow {
    /// Grid point index.
    pub k: usize,
    /// `q'(s_k⁻)`.
    pub dq: Vec<f64>,
    /// `q''(s_k⁻)`.
    pub ddq: Vec<f64>,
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
            q: JointSeries::zeros(np, n),
            dq: JointSeries::zeros(np, n),
            ddq: JointSeries::zeros(np, n),
            mid_q: JointSeries::zeros(nm, n),
            mid_dq: JointSeries::zeros(nm, n),
            mid_ddq: JointSeries::zeros(nm, n),
            m: JointSeries::zeros(nm, n),
            c: JointSeries::zeros(nm, n),
            g: JointSeries::zeros(nm, n),
            d: robot.viscous_friction().map(|_| JointSeries::zeros(nm, n)),
            s,
            s_mid,
            before: Vec::new(),
        };
        for k in 0..np {
            out.evaluate_point(path, k)?;
        }
        for k in 0..nm {
            out.evaluate_midpoint(robot, path, k)?;
        }
        out.evaluate_below(path)?;
        Ok(out)
    }

    /// Fills [`PathSamples::before`] at the path's breakpoints that are grid points (the
    /// grid points of `s` elsewhere: the path is smooth there).
    pub(crate) fn evaluate_below(&mut self, path: &dyn JointPath) -> Result<()> {
        self.before.clear();
        let n = self.dof;
        let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for x in path.breakpoints() {
            let Ok(k) = self.s.binary_search_by(|v| v.total_cmp(&x)) else {
                continue;
            };
            if k == 0 || k + 1 == self.s.len() {
                continue;
            }
            path.eval_before(x, &mut q, &mut dq, &mut ddq)?;
            if dq != self.dq.at(k) || ddq != self.ddq.at(k) {
                self.before.push(PointBelow {
                    k,
                    dq: dq.clone(),
                    ddq: ddq.clone(),
                });
            }
        }
        self.before.sort_by_key(|b| b.k);
        self.before.dedup_by_key(|b| b.k);
        Ok(())
    }

    /// The values from below at grid point k, if they differ there.
    pub fn below(&self, k: usize) -> Option<&PointBelow> {
        if self.before.is_empty() {
            return None;
        }
        self.before
            .binary_search_by_key(&k, |b| b.k)
            .ok()
            .map(|i| &self.before[i])
    }

    /// Evaluates `q, q', q''` at grid point k (`s[k]` set).
    pub(crate) fn evaluate_point(&mut self, path: &dyn JointPath, k: usize) -> Result<()> {
        path.eval(
            self.s[k],
            self.q.at_mut(k),
            self.dq.at_mut(k),
            self.ddq.at_mut(k),
        )
    }

    /// Evaluates the path and the model at midpoint k (`s_mid[k]` set): `q, q', q''` and the
    /// path coefficients `m, c, g` (and `d` with viscous friction) there.
    pub(crate) fn evaluate_midpoint(
        &mut self,
        robot: &dyn Robot,
        path: &dyn JointPath,
        k: usize,
    ) -> Result<()> {
        path.eval(
            self.s_mid[k],
            self.mid_q.at_mut(k),
            self.mid_dq.at_mut(k),
            self.mid_ddq.at_mut(k),
        )?;
        robot.path_coefficients(
            self.mid_q.at(k),
            self.mid_dq.at(k),
            self.mid_ddq.at(k),
            &mut PathCoefficients {
                m: self.m.at_mut(k),
                c: self.c.at_mut(k),
                g: self.g.at_mut(k),
            },
        );
        if let Some(d) = self.d.as_mut() {
            viscous_path_coefficient(robot, self.mid_dq.at(k), d.at_mut(k));
        }
        Ok(())
    }

    /// Number of intervals N.
    pub fn intervals(&self) -> usize {
        self.s_mid.len()
    }

    /// Interval widths `Δs_k`.
    pub fn ds(&self) -> Vec<f64> {
        self.s.windows(2).map(|w| w[1] - w[0]).collect()
    }
}
