//! The state of one guaranteed run across its rounds: the current grid, its samples and
//! coefficients, the exact rows, and the move to a refined grid.

#[allow(unused_imports)]
use super::*;

impl<'a> Run<'a> {
    /// Records a round's solution: its duration and the solves that ran for it.
    pub(super) fn record(&mut self, solution: &Solution) {
        let round = self.durations.len();
        self.durations.push(solution.terms().duration);
        let attempts = solution.report().attempts.iter().cloned();
        self.solves.extend(attempts.map(|a| Attempt { round, ..a }));
    }

    /// The run on `base`'s grid, graded toward rest ends if `grade`.
    pub(super) fn new(
        base: Arc<DiscreteProblem>,
        guarantee: &'a LimitGuarantee,
        rate_hz: f64,
        grade: bool,
    ) -> Result<Self> {
        let p = base.problem();
        let samples = base.samples_arc().clone();
        let initial_points = samples.s.len();
        let coefficients = Arc::new(GridCoefficients::evaluate(p.robot.as_ref(), &samples, None));
        let mut run = Run {
            base,
            guarantee,
            rate_hz,
            samples,
            coefficients,
            original: true,
            exact: ExactRows::default(),
            durations: Vec::new(),
            solves: Vec::new(),
            initial_points,
            current: None,
            budget_hit: false,
            tightened_infeasible: false,
            rest_ends: (false, false),
            saw: None,
        };
        let last = run.samples.s.len() - 1;
        run.rest_ends = (at_rest(&run.samples, 0), at_rest(&run.samples, last));
        if grade {
            run.prepare_grid()?;
        }
        Ok(run)
    }
    pub(super) fn set(&self) -> &LimitSet {
        self.base.limits()
    }
    /// Grades the grid toward a path end where `q' = 0` (a zero-inertia end: the speed can
    /// jump there, and the first interval's width sets how much time the discretization loses);
    /// every row kind gets its end-point rows in the graded zone from the start, since the
    /// exact values there are O(1) off the midpoint ones whatever the width. Puts grid points
    /// on the path's breakpoints ([`JointPath::breakpoints`](crate::JointPath::breakpoints):
    /// there the torque has a kink, which inside an interval would peak between the checks).
    pub(super) fn prepare_grid(&mut self) -> Result<()> {
        let s = &self.samples.s;
        let last = s.len() - 1;
        let mut marks = Marks::new(last);
        let mut zones = Vec::new();
        for (k, zone) in [(0, (s[0], s[1])), (last, (s[last - 1], s[last]))] {
            if at_rest(&self.samples, k) {
                marks.focus(s[k], (zone.1 - zone.0) * END_GRADING);
                zones.push(zone);
            }
        }
        let breaks = self.base.problem().path.breakpoints();
        if breaks.len() <= last / MAX_BREAKPOINTS_PER {
            for x in breaks {
                let k = s.partition_point(|&v| v <= x).clamp(1, last) - 1;
                let w = s[k + 1] - s[k];
                // a break next to a grid point is left to it (a sliver would only cost time)
                if (x - s[k]).min(s[k + 1] - x) > BREAK_SNAP * w {
                    marks.focus(x, w);
                }
            }
        }
        if !marks.any() {
            return Ok(());
        }
        let points = refine::refine(s, &marks);
        if points.len() > self.guarantee.max_points {
            return Ok(());
        }
        let rows = self.row_components();
        let mut keys = Vec::new();
        for &x in points
            .iter()
            .filter(|x| zones.iter().any(|z| z.0 <= **x && **x <= z.1))
        {
            keys.extend(rows.iter().map(|&(source, i)| (x.to_bits(), source, i)));
        }
        self.exact.add(keys);
        self.regrid(points)
    }
    /// Every `(source, component)` of a kind with linear rows.
    pub(super) fn row_components(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for (source, c) in self.set().iter().enumerate() {
            if c.has_rows() {
                out.extend((0..c.components()).map(|i| (source, i)));
            }
        }
        out
    }
    /// Moves to the grid `points` (which contains the current one).
    pub(super) fn regrid(&mut self, points: Vec<f64>) -> Result<()> {
        let p = self.base.problem();
        let (robot, path) = (p.robot.as_ref(), p.path.as_ref());
        let samples = refine::resample(&self.samples, &points, robot, path)?;
        self.coefficients = Arc::new(GridCoefficients::refined(
            robot,
            &samples,
            &self.coefficients,
            &self.samples,
        ));
        self.samples = Arc::new(samples);
        self.original = false;
        self.current = None;
        Ok(())
    }
    /// The discretized problem of this round: the current grid with its exact rows.
    pub(super) fn discrete(&mut self) -> Result<Arc<DiscreteProblem>> {
        let plain = if self.original {
            self.base.clone()
        } else {
            let problem = Problem {
                grid: Grid::from_points(self.samples.s.clone())?,
                ..self.base.problem().clone()
            };
            Arc::new(DiscreteProblem::with_samples(
                Arc::new(problem),
                self.samples.clone(),
                self.set().clone(),
            )?)
        };
        let discrete = if self.exact.is_empty() {
            self.exact.rows = 0;
            plain
        } else {
            let merged = plain.with_extra_rows(Arc::new(self.exact_rows(&plain)));
            self.exact.rows = merged.constraints().rows().len() - plain.constraints().rows().len();
            Arc::new(merged)
        };
        self.current = Some(discrete.clone());
        Ok(discrete)
    }
    /// The end-point rows of `exact` on the current grid (of `plain`'s boundary speeds), on
    /// both sides of their points, rebuilt about each reference for kinds with `√b` terms.
    pub(super) fn exact_rows(&self, plain: &DiscreteProblem) -> refine::ExactRowSource {
        let cons = plain.constraints();
        let mut points = Vec::with_capacity(2 * self.exact.keys.len());
        for group in self.exact.keys.chunk_by(|x, y| x.0 == y.0) {
            let wanted: Vec<(usize, usize)> =
                group.iter().map(|&(_, source, i)| (source, i)).collect();
            // interval p − 1's rows before interval p's: the rows come sorted by interval
            points.push(((group[0].0, End::Finish), wanted.clone()));
            points.push(((group[0].0, End::Start), wanted));
        }
        refine::ExactRowSource {
            samples: self.samples.clone(),
            coefficients: self.coefficients.clone(),
            set: self.set().clone(),
            points,
            allowance: ROW_ALLOWANCE * self.guarantee.tolerance,
            pinned: (cons.b_start(), cons.b_end()),
        }
    }
    /// Moves to the next round: the refined grid (if any), its split intervals' new points
    /// inheriting the rows of their ends.
    pub(super) fn advance(&mut self, sol: &Solution, next: Option<Vec<f64>>) -> Result<()> {
        let Some(points) = next.filter(|p| p.len() <= self.guarantee.max_points) else {
            return Ok(());
        };
        self.inherit_rows(sol.profile().s(), &points);
        self.regrid(points)
    }
    /// New points of a split interval get, on both sides, the rows its end points have (the
    /// limits that bind at its ends bind inside it too), so that splitting needs no extra round.
    pub(super) fn inherit_rows(&mut self, old: &[f64], new: &[f64]) {
        let mut j = 0;
        let mut added = Vec::new();
        // the parents' keys, looked up once per split interval
        let mut parents: (usize, Vec<(usize, usize)>) = (usize::MAX, Vec::new());
        for &x in new {
            while j + 1 < old.len() && old[j + 1] <= x {
                j += 1;
            }
            if old[j] == x || j + 1 >= old.len() {
                continue;
            }
            if parents.0 != j {
                parents.1.clear();
                for parent in [old[j], old[j + 1]] {
                    let keys = self.exact.at(parent.to_bits());
                    parents
                        .1
                        .extend(keys.iter().map(|&(_, source, i)| (source, i)));
                }
                parents.0 = j;
            }
            added.extend(
                parents
                    .1
                    .iter()
                    .map(|&(source, i)| (x.to_bits(), source, i)),
            );
        }
        self.exact.add(added);
    }
}
