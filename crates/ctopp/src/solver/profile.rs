//! The solver's output: the profile `(s_k, b_k, a_k)` and its exact timing (formulation §2),
//! with `s̈` piecewise constant, or continuous and piecewise linear in `s` under a third-order
//! limit (formulation §8.2, [`Profile::continuous`]).

use crate::error::{Error, Result, Stage};
use crate::solver::quadrature::{inverse_time, path_time};

/// `b_k = ṡ²(s_k)` at grid points, `a_k = s̈` on each interval, with `b_{k+1} − b_k = 2 a_k Δs_k`.
///
/// The fields are private so that `a` always agrees with `b`: a profile is made from `b` alone
/// ([`Profile::from_b`]) and only [`Profile::pin_ends`] changes it, keeping the agreement.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    s: Vec<f64>,
    b: Vec<f64>,
    a: Vec<f64>,
    /// `s̈` at the grid points when it is continuous (formulation §8.2); `a` then holds each
    /// interval's mean `(b_{k+1} − b_k)/(2Δs_k)`.
    a_points: Option<Vec<f64>>,
}

/// `b = ṡ²`, `a = s̈` and `a' = ds̈/ds` at a point of a profile (`s⃛ = √b a'`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointState {
    /// `ṡ²`.
    pub b: f64,
    /// `s̈`.
    pub a: f64,
    /// `ds̈/ds`.
    pub da: f64,
}

impl Profile {
    /// A profile from `b` at the grid points; `a` follows from `b` so the two agree exactly.
    /// Round-off negatives in `b` are clipped to 0.
    pub fn from_b(s: Vec<f64>, b: Vec<f64>) -> Result<Self> {
        if s.len() != b.len() || s.len() < 2 {
            return Err(Error::invalid(
                "profile",
                format!(
                    "needs one b per grid point and at least 2 points, got {} points and {} values",
                    s.len(),
                    b.len()
                ),
            ));
        }
        let b: Vec<f64> = b.into_iter().map(|v| v.max(0.0)).collect();
        let a = mean_accelerations(&s, &b);
        Ok(Profile {
            s,
            b,
            a,
            a_points: None,
        })
    }

    /// A profile with `s̈` continuous (formulation §8.2): `a_points` at the grid points, `s̈`
    /// linear in `s` on each interval (`b` quadratic, `b_{k+1} − b_k = Δs_k (a_k + a_{k+1})`),
    /// except that an end at rest with `s̈ = 0` is a constant-path-jerk arc
    /// (`b_1 = 1.5 Δs_0 a_1`). `b` is taken as given (the caller's relation holds to round-off).
    pub fn continuous(s: Vec<f64>, b: Vec<f64>, a_points: Vec<f64>) -> Result<Self> {
        if a_points.len() != s.len() || s.len() < 4 {
            return Err(Error::invalid(
                "profile",
                format!(
                    "a continuous s̈ needs one value per grid point and at least 4 points, got {} points and {} values",
                    s.len(),
                    a_points.len()
                ),
            ));
        }
        let mut p = Profile::from_b(s, b)?;
        p.a_points = Some(a_points);
        Ok(p)
    }

    /// `s̈` at the grid points, when it is continuous ([`Profile::continuous`]).
    pub fn a_points(&self) -> Option<&[f64]> {
        self.a_points.as_deref()
    }

    /// Whether interval k is an end arc of constant path jerk from or to rest.
    pub fn is_arc(&self, k: usize) -> bool {
        let n = self.a.len();
        match &self.a_points {
            Some(ap) if k == 0 => self.b[0] == 0.0 && ap[0] == 0.0,
            Some(ap) if k == n - 1 => self.b[n] == 0.0 && ap[n] == 0.0,
            _ => false,
        }
    }

    /// `b`, `a`, `a'` at offset `σ ∈ [0, Δs_k]` into interval k (piecewise-constant `s̈`:
    /// `a' = 0`; the arcs of [`Profile::continuous`]: `a ∝ r^{1/3}`, `b ∝ r^{4/3}` in the
    /// distance `r` from the end at rest).
    pub fn point_state(&self, k: usize, sigma: f64) -> PointState {
        let ds = self.s[k + 1] - self.s[k];
        let Some(ap) = &self.a_points else {
            let a = self.a[k];
            return PointState {
                b: (self.b[k] + 2.0 * a * sigma).max(0.0),
                a,
                da: 0.0,
            };
        };
        if self.is_arc(k) {
            let (r, edge, sign) = if k == 0 {
                (sigma, k + 1, 1.0)
            } else {
                (ds - sigma, k, -1.0)
            };
            let x = (r / ds).clamp(0.0, 1.0);
            let a = ap[edge] * x.cbrt();
            let da = if r > 0.0 { sign * a / (3.0 * r) } else { 0.0 };
            return PointState {
                b: self.b[edge] * x * x.cbrt(),
                a,
                da,
            };
        }
        let da = (ap[k + 1] - ap[k]) / ds;
        PointState {
            b: (self.b[k] + 2.0 * ap[k] * sigma + da * sigma * sigma).max(0.0),
            a: ap[k] + da * sigma,
            da,
        }
    }

    /// Time from `s_k` to `s_k + σ` on interval k (exact, or to round-off by quadrature for the
    /// quadratic `b` of a continuous `s̈`).
    pub fn time_into(&self, k: usize, sigma: f64) -> f64 {
        let ds = self.s[k + 1] - self.s[k];
        match &self.a_points {
            None => {
                let (v0, v) = (self.b[k].sqrt(), self.point_state(k, sigma).b.sqrt());
                if v0 + v > 0.0 {
                    2.0 * sigma / (v0 + v)
                } else {
                    0.0
                }
            }
            Some(_) if self.is_arc(k) => self.arc_time(k, sigma, ds),
            Some(ap) => path_time(self.b[k], ap[k], (ap[k + 1] - ap[k]) / ds, sigma),
        }
    }

    /// On an arc, `t = 3r/√b(r)` from the end at rest (`r^{1/3}` in the distance `r`).
    fn arc_time(&self, k: usize, sigma: f64, ds: f64) -> f64 {
        let edge = if k == 0 { k + 1 } else { k };
        let whole = 3.0 * ds / self.b[edge].sqrt();
        if k == 0 {
            whole * (sigma / ds).clamp(0.0, 1.0).cbrt()
        } else {
            whole * (1.0 - ((ds - sigma) / ds).clamp(0.0, 1.0).cbrt())
        }
    }

    /// The offset `σ` into interval k reached `elapsed` seconds after `s_k`
    /// (the inverse of [`Profile::time_into`]).
    pub fn offset_after(&self, k: usize, elapsed: f64) -> f64 {
        let ds = self.s[k + 1] - self.s[k];
        let whole = self.time_into(k, ds);
        if elapsed >= whole {
            return ds;
        }
        if elapsed <= 0.0 {
            return 0.0;
        }
        match &self.a_points {
            None => {
                let (v0, a) = (self.b[k].sqrt(), self.a[k]);
                (v0 * elapsed + 0.5 * a * elapsed * elapsed).clamp(0.0, ds)
            }
            Some(_) if self.is_arc(k) => {
                let x = elapsed / whole;
                if k == 0 {
                    ds * x * x * x
                } else {
                    ds * (1.0 - (1.0 - x).powi(3))
                }
            }
            Some(ap) => inverse_time(self.b[k], ap[k], (ap[k + 1] - ap[k]) / ds, ds, elapsed),
        }
    }

    /// Grid points `s_k`.
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// `b_k = ṡ²` at the grid points.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// `a_k = s̈` on each interval.
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// Number of intervals N.
    pub fn intervals(&self) -> usize {
        self.a.len()
    }

    /// `b̂_k = (b_k + b_{k+1})/2`, the interval's mean `ṡ²` that the rows constrain.
    pub fn b_mid(&self, k: usize) -> f64 {
        0.5 * (self.b[k] + self.b[k + 1])
    }

    /// Sets `b_0` and `b_N` to the boundary values exactly (removing solver round-off) and
    /// recomputes the two end accelerations so that `a` still agrees with `b`.
    pub fn pin_ends(&mut self, b_start: f64, b_end: f64) {
        let n = self.a.len();
        if self.a_points.is_some() {
            // the continuous profile's relation is kept by its builder; only round-off here
            self.b[0] = b_start;
            self.b[n] = b_end;
            self.a = mean_accelerations(&self.s, &self.b);
            return;
        }
        self.b[0] = b_start;
        self.b[n] = b_end;
        for k in [0, n - 1] {
            self.a[k] = (self.b[k + 1] - self.b[k]) / (2.0 * (self.s[k + 1] - self.s[k]));
        }
    }

    /// `Δt_k = 2 Δs_k / (√b_k + √b_{k+1})`, exact for `b` linear in `s`.
    pub fn interval_times(&self) -> Result<Vec<f64>> {
        let mut dt = Vec::with_capacity(self.a.len());
        if self.a_points.is_some() {
            for k in 0..self.a.len() {
                let t = self.time_into(k, self.s[k + 1] - self.s[k]);
                if !(t.is_finite() && t >= 0.0) {
                    return Err(Error::Numerical {
                        stage: Stage::Timing,
                        why: format!(
                            "the speed profile is not positive inside interval [{}, {}], which is never traversed",
                            self.s[k],
                            self.s[k + 1]
                        ),
                    });
                }
                dt.push(t);
            }
            return Ok(dt);
        }
        for k in 0..self.a.len() {
            let v = self.b[k].sqrt() + self.b[k + 1].sqrt();
            if v <= 0.0 {
                return Err(Error::Numerical {
                    stage: Stage::Timing,
                    why: format!(
                        "the speed is zero at both ends of interval [{}, {}], which is never traversed",
                        self.s[k],
                        self.s[k + 1]
                    ),
                });
            }
            dt.push(2.0 * (self.s[k + 1] - self.s[k]) / v);
        }
        Ok(dt)
    }

    /// Times `t_k` at the grid points, from `t_0 = 0`.
    pub fn times(&self) -> Result<Vec<f64>> {
        let mut t = Vec::with_capacity(self.b.len());
        t.push(0.0);
        for dt in self.interval_times()? {
            let last = t[t.len() - 1];
            t.push(last + dt);
        }
        Ok(t)
    }

    /// Total duration `T = Σ Δt_k`.
    pub fn duration(&self) -> Result<f64> {
        Ok(self.interval_times()?.iter().sum())
    }

    /// Path speed `ṡ_k = √b_k` (not its square) at the grid points.
    pub fn speeds(&self) -> Vec<f64> {
        self.b.iter().map(|b| b.sqrt()).collect()
    }
}

/// `(b_{k+1} − b_k)/(2Δs_k)` per interval: `s̈` of a piecewise-constant profile, the mean `s̈`
/// over `s` of a continuous one.
fn mean_accelerations(s: &[f64], b: &[f64]) -> Vec<f64> {
    s.windows(2)
        .zip(b.windows(2))
        .map(|(s, b)| (b[1] - b[0]) / (2.0 * (s[1] - s[0])))
        .collect()
}
