//! The exact end-point rows: the model's coefficients at the grid points, and the rows that
//! hold a limit on either side of a grid point exactly (formulation §2.6).

#[allow(unused_imports)]
use super::*;

/// The path coefficients `m, c, g` of formulation §1 at the grid points (the samples hold them at
/// the midpoints): the exact torque on either side of a grid point is `m a + c b + g` with
/// that side's `a`.
#[derive(Debug, Clone, PartialEq)]
pub struct GridCoefficients {
    /// The grid points.
    pub s: Vec<f64>,
    /// `m` at the grid points.
    pub m: JointSeries,
    /// `c` at the grid points.
    pub c: JointSeries,
    /// `g` at the grid points.
    pub g: JointSeries,
    /// Viscous friction `D` per joint, if the robot has it (`τ` gains `D q̇`).
    pub viscous: Option<Vec<f64>>,
    /// `m, c, g` from below at the grid points of [`PathSamples::before`], in its order.
    pub below: Vec<[Vec<f64>; 3]>,
}

impl GridCoefficients {
    /// Evaluates the model at every grid point of `samples`, reusing `old`'s values at the
    /// points it has (refined grids keep every old point exactly).
    pub fn evaluate(robot: &dyn Robot, samples: &PathSamples, old: Option<&Self>) -> Self {
        Self::evaluate_reusing(robot, samples, old, None)
    }

    /// [`GridCoefficients::evaluate`] on a grid refined from `old` (on `old_samples`' grid),
    /// also reusing the path coefficients of `old_samples`' midpoints at new points that are
    /// old midpoints (every halved interval's new point).
    pub fn refined(
        robot: &dyn Robot,
        samples: &PathSamples,
        old: &Self,
        old_samples: &PathSamples,
    ) -> Self {
        Self::evaluate_reusing(robot, samples, Some(old), Some(old_samples))
    }

    fn evaluate_reusing(
        robot: &dyn Robot,
        samples: &PathSamples,
        old: Option<&Self>,
        mids: Option<&PathSamples>,
    ) -> Self {
        let n = samples.dof;
        let np = samples.s.len();
        let mut out = GridCoefficients {
            s: samples.s.clone(),
            m: JointSeries::zeros(np, n),
            c: JointSeries::zeros(np, n),
            g: JointSeries::zeros(np, n),
            viscous: robot.viscous_friction().map(<[f64]>::to_vec),
            below: Vec::with_capacity(samples.before.len()),
        };
        let mut j = 0;
        for k in 0..np {
            if let Some(old) = old {
                while j + 1 < old.s.len() && old.s[j + 1] <= samples.s[k] {
                    j += 1;
                }
                if old.s.get(j) == Some(&samples.s[k]) {
                    out.m.at_mut(k).copy_from_slice(old.m.at(j));
                    out.c.at_mut(k).copy_from_slice(old.c.at(j));
                    out.g.at_mut(k).copy_from_slice(old.g.at(j));
                    continue;
                }
                if let Some(mids) = mids.filter(|m| m.s_mid.get(j) == Some(&samples.s[k])) {
                    out.m.at_mut(k).copy_from_slice(mids.m.at(j));
                    out.c.at_mut(k).copy_from_slice(mids.c.at(j));
                    out.g.at_mut(k).copy_from_slice(mids.g.at(j));
                    continue;
                }
            }
            robot.path_coefficients(
                samples.q.at(k),
                samples.dq.at(k),
                samples.ddq.at(k),
                &mut PathCoefficients {
                    m: out.m.at_mut(k),
                    c: out.c.at_mut(k),
                    g: out.g.at_mut(k),
                },
            );
        }
        for point in &samples.before {
            let mut mcg = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            let [m, c, g] = &mut mcg;
            let coefficients = &mut PathCoefficients { m, c, g };
            robot.path_coefficients(samples.q.at(point.k), &point.dq, &point.ddq, coefficients);
            out.below.push(mcg);
        }
        out
    }

    /// `q', q'', m, c, g` at grid point k, from below (`below`, the side of the interval
    /// ending there) or above: they differ where `q''` jumps (a Hermite knot).
    pub fn point<'a>(&'a self, samples: &'a PathSamples, k: usize, below: bool) -> PointValues<'a> {
        let found = match below {
            true => samples.before.binary_search_by_key(&k, |b| b.k).ok(),
            false => None,
        };
        match found {
            Some(i) => {
                let (p, [m, c, g]) = (&samples.before[i], &self.below[i]);
                PointValues {
                    dq: &p.dq,
                    ddq: &p.ddq,
                    m,
                    c,
                    g,
                }
            }
            None => PointValues {
                dq: samples.dq.at(k),
                ddq: samples.ddq.at(k),
                m: self.m.at(k),
                c: self.c.at(k),
                g: self.g.at(k),
            },
        }
    }

    /// The exact joint velocity, acceleration and torque at grid point k for `(a, b)`, from
    /// below (`below`: the interval ending at k) or above.
    pub fn motion(
        &self,
        samples: &PathSamples,
        (k, below): (usize, bool),
        a: f64,
        b: f64,
        out: &mut Motion,
    ) {
        let PointValues { dq, ddq, m, c, g } = self.point(samples, k, below);
        let v = b.max(0.0).sqrt();
        for i in 0..dq.len() {
            out.qd[i] = dq[i] * v;
            out.qdd[i] = dq[i] * a + ddq[i] * b;
            out.tau[i] = m[i] * a + c[i] * b + g[i];
        }
        if let Some(viscous) = &self.viscous {
            for ((tau, d), qd) in out.tau.iter_mut().zip(viscous).zip(&out.qd) {
                *tau += d * qd;
            }
        }
    }
}

/// The path and model values at one side of a grid point ([`GridCoefficients::point`]).
#[derive(Debug, Clone, Copy)]
pub struct PointValues<'a> {
    /// `q'`.
    pub dq: &'a [f64],
    /// `q''`.
    pub ddq: &'a [f64],
    /// `m`.
    pub m: &'a [f64],
    /// `c`.
    pub c: &'a [f64],
    /// `g`.
    pub g: &'a [f64],
}

/// Joint velocity, acceleration and torque at one point (scratch for [`GridCoefficients::motion`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// `q̇`.
    pub qd: Vec<f64>,
    /// `q̈`.
    pub qdd: Vec<f64>,
    /// `τ`.
    pub tau: Vec<f64>,
}

impl Motion {
    /// Zeros for `dof` joints.
    pub fn new(dof: usize) -> Self {
        Motion {
            qd: vec![0.0; dof],
            qdd: vec![0.0; dof],
            tau: vec![0.0; dof],
        }
    }

    /// The state the limits see at grid point k of `samples` with this motion.
    pub fn state<'a>(&'a self, samples: &'a PathSamples, k: usize, a: f64, b: f64) -> State<'a> {
        State {
            s: samples.s[k],
            b,
            sd: b.max(0.0).sqrt(),
            sdd: a,
            q: samples.q.at(k),
            qd: &self.qd,
            qdd: &self.qdd,
            tau: &self.tau,
        }
    }
}

/// Which end of its interval a grid point is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum End {
    /// `s_k`, the start of interval k.
    Start,
    /// `s_{k+1}`, the end of interval k.
    Finish,
}

/// Builds the exact rows of interval k at one of its end points `s_p`, for every constraint of
/// a set that gives rows ([`Form::Linear`](crate::discrete::constraints::Form::Linear)) and every `(source, component)` asked
/// for. At a fixed point such a value is affine in `(a, b)`: `v = α a + β b + v₀`, read off
/// [`Constraint::values`](crate::discrete::constraints::Constraint::values) at three states; on interval
/// k's side `b_p = b̂_k ∓ Δs_k a_k`, so the row is `α ∓ β Δs_k` on `a_k` and `β` on `b̂_k`. The
/// bounds are widened by the relative `allowance` (as
/// [`range_ratio`](crate::discrete::constraints::range_ratio) measures them). Rows that do not depend
/// on `(a, b̂)` are left out (the midpoint rows and the speed caps cover those). Holds its
/// scratch buffers, so that building many rows does not allocate.
///
/// Kinds with `√b` terms ([`Form::Sqrt`](crate::discrete::constraints::Form::Sqrt))
/// are not affine in `(a, b)`: their rows are the sides of
/// [`SqrtForm::sqrt_sides`](crate::discrete::constraints::SqrtForm::sqrt_sides) at the point, linearized
/// in `b_p` about the reference set by [`EndPointRows::linearize_about`] (conservative tangents
/// and chords, exact at the reference, as the midpoint rows are; see [`crate::strategy::scp`]).
#[derive(Debug, Clone)]
pub struct EndPointRows {
    motion: Motion,
    values: [Vec<Vec<f64>>; 3],
    /// The point (`s` as bits, and whether from below where the path jumps) whose values
    /// `values` holds: both sides of a point share them elsewhere.
    at: Option<(u64, bool)>,
    sqrt: SqrtScratch,
}

/// What the end-point rows of kinds with `√b` terms are linearized about, and their scratch.
#[derive(Debug, Clone, Default)]
struct SqrtScratch {
    /// `b` at the grid points of the reference (none: the `√b` terms dropped, as first built).
    reference: Option<Vec<f64>>,
    /// `b` at the first and last grid point, pinned by the boundary speeds.
    pinned: (f64, f64),
    d: Vec<f64>,
    sides: Vec<(usize, SqrtSide)>,
    rows: Vec<Row>,
}

impl EndPointRows {
    /// Scratch for `set` on a robot of `dof` joints.
    pub fn new(set: &LimitSet, dof: usize) -> Self {
        let buffer = || set.iter().map(|c| vec![0.0; c.components()]).collect();
        EndPointRows {
            motion: Motion::new(dof),
            values: [buffer(), buffer(), buffer()],
            at: None,
            sqrt: SqrtScratch {
                d: vec![0.0; dof],
                ..SqrtScratch::default()
            },
        }
    }

    /// Linearizes the rows of kinds with `√b` terms about `reference` (`b` at the grid
    /// points; `None`: drop those terms), with `b` pinned to `pinned` at the path's two ends
    /// (there the `√` terms are constants and the rows exact).
    pub fn linearize_about(&mut self, reference: Option<&[f64]>, pinned: (f64, f64)) {
        self.sqrt.reference = reference.map(<[f64]>::to_vec);
        self.sqrt.pinned = pinned;
    }

    /// Appends interval k's rows at `end` for the `(source, component)` pairs in `wanted` to
    /// `out`, as `(k, row)`. The values at the point are kept for the next call at the same
    /// point (the other side), so use one scratch per problem (path, robot and `set`).
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        samples: &PathSamples,
        coefficients: &GridCoefficients,
        set: &LimitSet,
        (k, end): (usize, End),
        allowance: f64,
        wanted: &[(usize, usize)],
        out: &mut Vec<(usize, Row)>,
    ) {
        let (p, sign) = match end {
            End::Start => (k, -1.0),
            End::Finish => (k + 1, 1.0),
        };
        let ds = samples.s[k + 1] - samples.s[k];
        // both sides of a point share its values unless the path jumps there
        let below = end == End::Finish && samples.below(p).is_some();
        let at = (samples.s[p].to_bits(), below);
        if self.at != Some(at) {
            for (values, (a, b)) in self
                .values
                .iter_mut()
                .zip([(0.0, 1.0), (1.0, 1.0), (0.0, 2.0)])
            {
                coefficients.motion(samples, (p, below), a, b, &mut self.motion);
                let state = self.motion.state(samples, p, a, b);
                for (source, c) in set.iter().enumerate() {
                    if c.has_rows() {
                        c.values(&state, &mut values[source]);
                    }
                }
            }
            self.at = Some(at);
        }
        let [base, along_a, along_b] = &self.values;
        for &(source, i) in wanted {
            let c = set.get(source);
            if !c.has_rows() {
                continue;
            }
            if c.needs_reference() {
                let at = (p, end == End::Finish, sign * ds, allowance);
                self.sqrt
                    .push_rows(samples, coefficients, (source, c, i), at, (k, out));
                continue;
            }
            let alpha = along_a[source][i] - base[source][i];
            let beta = along_b[source][i] - base[source][i];
            let offset = base[source][i] - beta;
            let row_alpha = alpha + sign * beta * ds;
            if row_alpha == 0.0 && beta == 0.0 {
                continue;
            }
            let (lo, hi) = c.bounds(i);
            let (lo, hi) = widened(lo, hi, allowance);
            let mut row = Row::new(c.kind(), i, [row_alpha, beta], [lo - offset, hi - offset])
                .with_offset(offset);
            row.source = source;
            out.push((k, row));
        }
    }
}

impl SqrtScratch {
    /// Interval k's rows at grid point p for component i of `c` (source `source`), a kind
    /// with `√b` terms: its sides at p linearized in `b_p = b̂_k + shift · a_k`.
    fn push_rows(
        &mut self,
        samples: &PathSamples,
        coefficients: &GridCoefficients,
        (source, c, i): (usize, &dyn crate::discrete::constraints::Constraint, usize),
        (p, below, shift, allowance): (usize, bool, f64, f64),
        (k, out): (usize, &mut Vec<(usize, Row)>),
    ) {
        let PointValues {
            dq, m, c: cb, g, ..
        } = coefficients.point(samples, p, below);
        let d = coefficients.viscous.as_ref().map(|viscous| {
            for ((d, v), dq) in self.d.iter_mut().zip(viscous).zip(dq) {
                *d = v * dq;
            }
            self.d.as_slice()
        });
        let model = PointModel { m, c: cb, g, d, dq };
        self.sides.clear();
        c.sqrt_sides(&model, allowance, &mut self.sides);
        let last = samples.s.len() - 1;
        let argument = match (p, &self.reference) {
            (0, _) => SqrtArgument::Fixed(self.pinned.0),
            (p, _) if p == last => SqrtArgument::Fixed(self.pinned.1),
            (p, Some(b)) => {
                SqrtArgument::About(crate::discrete::constraints::sqrt_rows::reference_at(b, p))
            }
            (_, None) => SqrtArgument::Dropped,
        };
        self.rows.clear();
        for (_, side) in self.sides.iter().filter(|(j, _)| *j == i) {
            side.push_rows_in(c.kind(), i, argument, shift, &mut self.rows);
        }
        for row in &self.rows {
            let mut row = *row;
            row.source = source;
            out.push((k, row));
        }
    }
}

/// One grid point's side (the point's `s` as bits) and the `(source, component)` pairs of its
/// exact rows.
pub type PointRows = ((u64, End), Vec<(usize, usize)>);

/// The refinement's exact end-point rows of one grid, as a problem's
/// [`ExtraRows`](crate::discrete::problem::ExtraRows): rebuilt about each reference the sequential convex
/// programming linearizes at (rows of kinds with `√b` terms depend on it; the others do not).
#[derive(Debug, Clone)]
pub struct ExactRowSource {
    /// The grid's samples.
    pub samples: Arc<PathSamples>,
    /// The model at its grid points.
    pub coefficients: Arc<GridCoefficients>,
    /// The limits.
    pub set: LimitSet,
    /// Per grid point (its `s` as bits) and side, the `(source, component)` pairs wanted.
    pub points: Vec<PointRows>,
    /// Relative widening of the bounds ([`widened`]).
    pub allowance: f64,
    /// `b` at the first and last grid point (the boundary speeds squared).
    pub pinned: (f64, f64),
}

impl crate::discrete::problem::ExtraRows for ExactRowSource {
    fn rows(&self, reference: Option<&[f64]>) -> Vec<(usize, Row)> {
        let s = &self.samples.s;
        let mut out = Vec::with_capacity(self.points.iter().map(|(_, w)| w.len()).sum());
        let mut scratch = EndPointRows::new(&self.set, self.samples.dof);
        scratch.linearize_about(reference, self.pinned);
        for ((bits, end), wanted) in &self.points {
            let at = f64::from_bits(*bits);
            let Ok(p) = s.binary_search_by(|x| x.total_cmp(&at)) else {
                continue;
            };
            let k = match end {
                End::Start if p + 1 < s.len() => p,
                End::Finish if p > 0 => p - 1,
                _ => continue,
            };
            scratch.build(
                &self.samples,
                &self.coefficients,
                &self.set,
                (k, *end),
                self.allowance,
                wanted,
                &mut out,
            );
        }
        out
    }
}

/// [`EndPointRows::build`] for every row component of `set` that `wanted` picks (allocating
/// its scratch; for one-off use).
pub fn end_point_rows(
    samples: &PathSamples,
    coefficients: &GridCoefficients,
    set: &LimitSet,
    at: (usize, End),
    allowance: f64,
    wanted: impl Fn(usize, usize) -> bool,
    out: &mut Vec<(usize, Row)>,
) {
    let pairs: Vec<(usize, usize)> = set
        .iter()
        .enumerate()
        .flat_map(|(source, c)| (0..c.components()).map(move |i| (source, i)))
        .filter(|&(source, i)| wanted(source, i))
        .collect();
    EndPointRows::new(set, samples.dof).build(
        samples,
        coefficients,
        set,
        at,
        allowance,
        &pairs,
        out,
    );
}
