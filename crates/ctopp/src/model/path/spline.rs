//! Joint-space paths through waypoints: a C² cubic spline per joint (natural, clamped or
//! not-a-knot ends), a C⁴ quintic spline (natural or clamped ends, [`quintic`]) or a C¹ cubic
//! Hermite spline (given `q'` at each waypoint), on `s ∈ [0, 1]`
//! with exact `q'`, `q''` and `q'''`. Knots default to the normalised cumulative chord length of the
//! waypoints; given knots may span any increasing range and are mapped onto `[0, 1]`.

use crate::error::{check_finite, Error, Result};
use crate::model::path::features::{FeatureKind, PathFeature};
use crate::model::path::position_limits::{LimitPolicy, PositionViolation, POSITION_TOLERANCE};
use crate::model::path::quintic::{self, Quintic};
use crate::model::path::spline_fit::{self, chord_knots, Cubic, SplineEnds, SplineKind};
use crate::model::path::waypoints::{check_points, drop_repeats, normalize_knots, refuse_dwells};
use crate::model::path::{JointPath, Side};
use crate::model::robot::JointInfo;
use crate::series::JointSeries;

impl SplineKind {
    /// Parses `"cubic"` or `"quintic"`.
    pub fn parse(text: &str) -> Result<Self> {
        match text {
            "cubic" => Ok(SplineKind::Cubic),
            "quintic" => Ok(SplineKind::Quintic),
            other => Err(Error::invalid(
                "path.spline",
                format!("must be \"cubic\" or \"quintic\", got \"{other}\""),
            )),
        }
    }
}

impl SplineEnds {
    /// Parses `"natural"`, `"clamped"` or `"not-a-knot"`.
    pub fn parse(text: &str) -> Result<Self> {
        match text {
            "natural" => Ok(SplineEnds::Natural),
            "clamped" => Ok(SplineEnds::Clamped),
            "not-a-knot" => Ok(SplineEnds::NotAKnot),
            other => Err(Error::invalid(
                "path.ends",
                format!("must be \"natural\", \"clamped\" or \"not-a-knot\", got \"{other}\""),
            )),
        }
    }
}

/// A `q'` sign change closer than this fraction of its segment to a knot is the knot's: a
/// clamped end (`q' = q'' = 0`) leaves round-off roots about `√ε h ≈ 1.5·10⁻⁸ h` from it, and a
/// grid point there would make an interval 10⁻⁹ wide, which the third-order program cannot
/// scale (issue 20: its SCP stalled on the Franka example).
const TURN_MARGIN: f64 = 1e-6;

/// A cubic or quintic spline through joint-space points: one polynomial per segment and joint.
#[derive(Debug, Clone)]
pub struct JointSplinePath {
    dof: usize,
    knots: Vec<f64>,
    /// Point values at the knots.
    values: JointSeries,
    /// `polys[seg * dof + j]`: joint `j` on segment `seg`, in `t = s − knots[seg]` (a cubic's
    /// two highest coefficients are zero).
    polys: Vec<Quintic>,
    kind: SplineKind,
    /// Things the input cleaning did that the user should know (dropped repeated waypoints).
    notes: Vec<String>,
}

impl JointSplinePath {
    /// The C² spline through `waypoints` at `knots` (default: normalised chord length, with
    /// repeated waypoints dropped and noted; given knots: any strictly increasing range).
    pub fn through(
        waypoints: &[Vec<f64>],
        knots: Option<&[f64]>,
        ends: SplineEnds,
    ) -> Result<Self> {
        Self::through_kind(waypoints, knots, ends, SplineKind::Cubic)
    }

    /// The cubic (C²) or quintic (C⁴) spline through `waypoints`, as [`Self::through`].
    pub fn through_kind(
        waypoints: &[Vec<f64>],
        knots: Option<&[f64]>,
        ends: SplineEnds,
        kind: SplineKind,
    ) -> Result<Self> {
        let field = "path.waypoints";
        if kind == SplineKind::Quintic {
            quintic::check_ends(ends)?;
        }
        let dof = check_points(field, waypoints)?;
        let (points, knots, notes) = match knots {
            Some(k) => {
                let (knots, _) = normalize_knots("path.knots", k, waypoints.len())?;
                refuse_dwells(field, waypoints, k)?;
                (waypoints.to_vec(), knots, Vec::new())
            }
            None => {
                let (points, note) = drop_repeats(field, waypoints)?;
                let knots = chord_knots(&points);
                (points, knots, note.into_iter().collect())
            }
        };
        let mut path = Self::interpolate(dof, knots, &points, ends, kind)?;
        path.notes = notes;
        Ok(path)
    }

    /// The cubic Hermite spline through `waypoints` with `velocities` (`dq/dx` at each
    /// waypoint, toppra's and scipy's `CubicHermiteSpline(x, y, dydx)`) at `knots` `x` in any
    /// strictly increasing range; `s = (x − x₀)/(x_n − x₀)`, so `q'(s) = (x_n − x₀)·dq/dx`.
    pub fn hermite(waypoints: &[Vec<f64>], knots: &[f64], velocities: &[Vec<f64>]) -> Result<Self> {
        let field = "path.waypoints";
        let dof = check_points(field, waypoints)?;
        if velocities.len() != waypoints.len() {
            return Err(Error::invalid(
                "path.velocities",
                format!(
                    "has {} rows for {} waypoints: give q' at each waypoint",
                    velocities.len(),
                    waypoints.len()
                ),
            ));
        }
        for (k, v) in velocities.iter().enumerate() {
            let at = format!("path.velocities[{k}]");
            if v.len() != dof {
                return Err(Error::invalid(
                    at,
                    format!("has {} values for {dof} joints", v.len()),
                ));
            }
            check_finite(&at, v)?;
        }
        let (unit, span) = normalize_knots("path.knots", knots, waypoints.len())?;
        refuse_dwells(field, waypoints, knots)?;
        let mut slopes = JointSeries::with_capacity(velocities.len(), dof);
        for (k, v) in velocities.iter().enumerate() {
            let scaled: Vec<f64> = v.iter().map(|x| x * span).collect();
            check_finite(&format!("path.velocities[{k}] × the knots' range"), &scaled)?;
            slopes.push(&scaled);
        }
        Self::fit(dof, unit, waypoints, SplineKind::Cubic, |u, y, j| {
            Ok(pad(spline_fit::hermite(u, y, &slopes.joint(j))))
        })
    }

    /// The spline through samples `(s_k, q_k)`; `s` strictly increasing, rescaled to `[0, 1]`.
    pub fn from_samples(s: &[f64], q: &[Vec<f64>], ends: SplineEnds) -> Result<Self> {
        Self::from_samples_kind(s, q, ends, SplineKind::Cubic)
    }

    /// The cubic or quintic spline through samples `(s_k, q_k)`, as [`Self::from_samples`].
    pub fn from_samples_kind(
        s: &[f64],
        q: &[Vec<f64>],
        ends: SplineEnds,
        kind: SplineKind,
    ) -> Result<Self> {
        if kind == SplineKind::Quintic {
            quintic::check_ends(ends)?;
        }
        let dof = check_points("path.samples", q)?;
        if s.len() != q.len() {
            return Err(Error::invalid(
                "path.samples",
                format!("has {} values of s for {} points", s.len(), q.len()),
            ));
        }
        check_finite("path.samples.s", s)?;
        if let Some(k) = (1..s.len()).find(|&k| s[k] <= s[k - 1]) {
            return Err(Error::invalid(
                format!("path.samples[{k}]"),
                format!("s = {} does not increase from the previous sample's {}: s must be strictly increasing", s[k], s[k - 1]),
            ));
        }
        let (knots, _) = normalize_knots("path.samples.s", s, q.len())?;
        refuse_dwells("path.samples", q, s)?;
        Self::interpolate(dof, knots, q, ends, kind)
    }

    /// Parses CSV text of rows `s, q1, …, qn` (a header row and `#` comments allowed).
    pub fn from_csv_str(text: &str, ends: SplineEnds) -> Result<Self> {
        Self::from_csv_str_kind(text, ends, SplineKind::Cubic)
    }

    /// The cubic or quintic spline through the rows of CSV text, as [`Self::from_csv_str`].
    pub fn from_csv_str_kind(text: &str, ends: SplineEnds, kind: SplineKind) -> Result<Self> {
        let (mut s, mut q) = (Vec::new(), Vec::new());
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                Error::invalid(format!("path file line {line}"), e.to_string())
            })?;
            let line = record.position().map_or(0, |p| p.line());
            let at = || format!("path file line {line}");
            if record.iter().all(str::is_empty) {
                continue;
            }
            let parsed: std::result::Result<Vec<f64>, _> =
                record.iter().map(|c| c.parse::<f64>()).collect();
            let row = match parsed {
                Ok(row) => row,
                Err(_) if s.is_empty() && q.is_empty() && &record[0] == "s" => continue,
                Err(_) => {
                    let bad = record
                        .iter()
                        .find(|c| c.parse::<f64>().is_err())
                        .unwrap_or("");
                    return Err(Error::invalid(at(), format!("`{bad}` is not a number (rows are `s, q1, …, qn`; only the first row may be a header starting with `s`)")));
                }
            };
            if row.len() < 2 {
                return Err(Error::invalid(at(), "needs s and at least one joint value"));
            }
            if let Some(first) = q.first().map(|r: &Vec<f64>| r.len()) {
                if row.len() - 1 != first {
                    return Err(Error::invalid(
                        at(),
                        format!(
                            "has {} joint values, the first row has {first}",
                            row.len() - 1
                        ),
                    ));
                }
            }
            check_finite(&at(), &row)?;
            if let Some(prev) = s.last() {
                if row[0] <= *prev {
                    return Err(Error::invalid(
                        at(),
                        format!("s = {} does not increase from {prev}", row[0]),
                    ));
                }
            }
            s.push(row[0]);
            q.push(row[1..].to_vec());
        }
        Self::from_samples_kind(&s, &q, ends, kind)
    }

    /// The interpolating spline of `kind` through `points` at `knots`.
    fn interpolate(
        dof: usize,
        knots: Vec<f64>,
        points: &[Vec<f64>],
        ends: SplineEnds,
        kind: SplineKind,
    ) -> Result<Self> {
        Self::fit(dof, knots, points, kind, |u, y, _| match kind {
            SplineKind::Cubic => Ok(pad(spline_fit::interpolating(u, y, ends))),
            SplineKind::Quintic => quintic::interpolating(u, y, ends),
        })
    }

    /// Fits one joint at a time with `fit(knots, values, joint)`.
    fn fit(
        dof: usize,
        knots: Vec<f64>,
        points: &[Vec<f64>],
        kind: SplineKind,
        fit: impl Fn(&[f64], &[f64], usize) -> Result<Vec<Quintic>>,
    ) -> Result<Self> {
        let mut values = JointSeries::with_capacity(points.len(), dof);
        points.iter().for_each(|p| values.push(p));
        let segments = knots.len() - 1;
        let mut polys = vec![[0.0; 6]; segments * dof];
        for j in 0..dof {
            for (seg, c) in fit(&knots, &values.joint(j), j)?.into_iter().enumerate() {
                polys[seg * dof + j] = c;
            }
        }
        Ok(JointSplinePath {
            dof,
            knots,
            values,
            polys,
            kind,
            notes: Vec::new(),
        })
    }

    /// Cubic or quintic.
    pub fn kind(&self) -> SplineKind {
        self.kind
    }

    /// The knots `s_k` of the waypoints (on `[0, 1]`).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The waypoint `k` (after repeated waypoints were dropped).
    pub fn waypoint(&self, k: usize) -> &[f64] {
        self.values.at(k)
    }

    /// What the input checks changed, to pass on as warnings (dropped repeated waypoints).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Checks the waypoints against the joints' position ranges: an error naming the first one
    /// outside (policy [`LimitPolicy::Error`]), or the list of them ([`LimitPolicy::Warn`]).
    pub fn check_waypoints(
        &self,
        joints: &[JointInfo],
        policy: LimitPolicy,
    ) -> Result<Vec<PositionViolation>> {
        let mut out = Vec::new();
        for k in 0..self.knots.len() {
            for (j, info) in joints.iter().enumerate().take(self.dof) {
                let Some((lo, hi)) = info.position else {
                    continue;
                };
                let v = self.values.at(k)[j];
                if v < lo - POSITION_TOLERANCE || v > hi + POSITION_TOLERANCE {
                    let bound = if v < lo { lo } else { hi };
                    if policy == LimitPolicy::Error {
                        return Err(Error::invalid(
                            format!("path.waypoints[{k}][{j}]"),
                            format!("joint {} ({}) = {v} is outside its position limits [{lo}, {hi}]: move the waypoint inside, or allow it explicitly", j + 1, info.name),
                        ));
                    }
                    out.push(PositionViolation {
                        joint: j,
                        name: info.name.clone(),
                        segment: k.min(self.knots.len() - 2),
                        s: self.knots[k],
                        value: v,
                        bound,
                    });
                }
            }
        }
        Ok(out)
    }

    /// Where the spline leaves the joints' position ranges (waypoints included): per segment
    /// and joint, the worst excursion, found exactly from the cubic's extrema.
    pub fn position_violations(&self, joints: &[JointInfo]) -> Vec<PositionViolation> {
        let mut out = Vec::new();
        for seg in 0..self.knots.len() - 1 {
            for (j, info) in joints.iter().enumerate().take(self.dof) {
                let Some((lo, hi)) = info.position else {
                    continue;
                };
                let (s_min, v_min, s_max, v_max) = self.segment_range(seg, j);
                let mut report = |s: f64, value: f64, bound: f64| {
                    out.push(PositionViolation {
                        joint: j,
                        name: info.name.clone(),
                        segment: seg,
                        s,
                        value,
                        bound,
                    });
                };
                if v_max > hi + POSITION_TOLERANCE {
                    report(s_max, v_max, hi);
                }
                if v_min < lo - POSITION_TOLERANCE {
                    report(s_min, v_min, lo);
                }
            }
        }
        out
    }

    /// The segment holding `s` (at a knot, the one on `side`; the end segments beyond `[0, 1]`)
    /// and the local `t = s − s_seg`.
    fn locate(&self, s: f64, side: Side) -> Result<(usize, f64)> {
        if !s.is_finite() {
            return Err(Error::invalid("s", format!("must be finite, got {s}")));
        }
        let after = match side {
            Side::After => self.knots.partition_point(|u| *u <= s),
            Side::Before => self.knots.partition_point(|u| *u < s),
        };
        let seg = after.saturating_sub(1).min(self.knots.len() - 2);
        Ok((seg, s - self.knots[seg]))
    }

    /// Joint `j`'s polynomial on segment `seg` and the segment's width.
    fn poly(&self, seg: usize, j: usize) -> (&Quintic, f64) {
        (
            &self.polys[seg * self.dof + j],
            self.knots[seg + 1] - self.knots[seg],
        )
    }

    /// Where joint `j`'s `q'` changes sign strictly inside segment `seg` (local `t`, in order):
    /// a cubic's closed form, a quintic's bisected quartic.
    fn turning_points(&self, seg: usize, j: usize) -> Vec<f64> {
        let (c, h) = self.poly(seg, j);
        match self.kind {
            SplineKind::Cubic => spline_fit::turning_points(&[c[0], c[1], c[2], c[3]], h),
            SplineKind::Quintic => {
                let derivative: Vec<f64> = (1..6).map(|i| c[i] * i as f64).collect();
                quintic::sign_changes(&derivative, h)
            }
        }
    }

    /// `(s_min, min, s_max, max)` of joint `j` on segment `seg`.
    fn segment_range(&self, seg: usize, j: usize) -> (f64, f64, f64, f64) {
        let (c, h) = self.poly(seg, j);
        let u0 = self.knots[seg];
        let mut best = (u0, c[0], u0, c[0]);
        let ends = [h];
        for t in self.turning_points(seg, j).iter().chain(&ends) {
            let v = quintic::eval(c, *t)[0];
            if v < best.1 {
                (best.0, best.1) = (u0 + t, v);
            }
            if v > best.3 {
                (best.2, best.3) = (u0 + t, v);
            }
        }
        best
    }
}

impl JointPath for JointSplinePath {
    fn dof(&self) -> usize {
        self.dof
    }

    fn breakpoints(&self) -> Vec<f64> {
        let n = self.knots.len();
        self.knots[1..n - 1].to_vec()
    }

    /// Every interior knot and every joint's turning point, in order of `s`.
    fn features(&self) -> Vec<PathFeature> {
        let n = self.knots.len();
        let width = |seg: usize| self.knots[seg + 1] - self.knots[seg];
        let mut out = Vec::with_capacity(n);
        for seg in 0..n - 1 {
            if seg > 0 {
                out.push(PathFeature {
                    s: self.knots[seg],
                    kind: FeatureKind::Knot,
                    width: width(seg - 1).min(width(seg)),
                });
            }
            let mut turns = Vec::new();
            for j in 0..self.dof {
                let h = width(seg);
                let inside = |t: &f64| *t > TURN_MARGIN * h && *t < (1.0 - TURN_MARGIN) * h;
                let roots = self.turning_points(seg, j).into_iter().filter(inside);
                turns.extend(roots.map(|t| PathFeature {
                    s: self.knots[seg] + t,
                    kind: FeatureKind::TurningPoint { joint: j },
                    width: h,
                }));
            }
            turns.sort_by(|a, b| a.s.total_cmp(&b.s));
            out.extend(turns);
        }
        out
    }

    fn eval(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) -> Result<()> {
        let (seg, t) = self.locate(s, Side::After)?;
        for j in 0..self.dof {
            [q[j], dq[j], ddq[j], _] = quintic::eval(self.poly(seg, j).0, t);
        }
        Ok(())
    }

    fn eval_before(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) -> Result<()> {
        let (seg, t) = self.locate(s, Side::Before)?;
        for j in 0..self.dof {
            [q[j], dq[j], ddq[j], _] = quintic::eval(self.poly(seg, j).0, t);
        }
        Ok(())
    }

    fn kind_name(&self) -> &'static str {
        "a joint spline"
    }

    /// Exact, from the polynomial of the segment on `side` of `s` (a cubic's `q'''` is constant
    /// per segment and jumps at knots; a quintic's is continuous).
    fn third_derivative(&self, s: f64, side: Side, dddq: &mut [f64]) -> Result<()> {
        let (seg, t) = self.locate(s, side)?;
        for (j, out) in dddq.iter_mut().enumerate().take(self.dof) {
            *out = quintic::eval(self.poly(seg, j).0, t)[3];
        }
        Ok(())
    }
}

/// A cubic's coefficients as a quintic's (the two highest zero).
fn pad(cubics: Vec<Cubic>) -> Vec<Quintic> {
    cubics
        .into_iter()
        .map(|c| [c[0], c[1], c[2], c[3], 0.0, 0.0])
        .collect()
}
