//! Checking a round's solution: the exact model on both sides of every grid point, at the
//! midpoints and at the output samples, and the exact end-point rows that follow.

#[allow(unused_imports)]
use super::*;

impl ExactRows {
    /// Adds `more`; returns how many are new.
    pub(super) fn add(&mut self, mut more: Vec<RowKey>) -> usize {
        if more.is_empty() {
            return 0;
        }
        more.sort_unstable();
        more.dedup();
        let before = self.keys.len();
        let old = std::mem::take(&mut self.keys);
        let mut out = Vec::with_capacity(before + more.len());
        let (mut i, mut j) = (0, 0);
        while i < old.len() && j < more.len() {
            match old[i].cmp(&more[j]) {
                std::cmp::Ordering::Less => {
                    out.push(old[i]);
                    i += 1;
                }
                std::cmp::Ordering::Greater => {
                    out.push(more[j]);
                    j += 1;
                }
                std::cmp::Ordering::Equal => {
                    out.push(old[i]);
                    i += 1;
                    j += 1;
                }
            }
        }
        out.extend_from_slice(&old[i..]);
        out.extend_from_slice(&more[j..]);
        self.keys = out;
        self.keys.len() - before
    }

    /// The keys at the grid point `bits`.
    pub(super) fn at(&self, bits: u64) -> &[RowKey] {
        let lo = self.keys.partition_point(|k| k.0 < bits);
        let hi = lo + self.keys[lo..].partition_point(|k| k.0 == bits);
        &self.keys[lo..hi]
    }

    pub(super) fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }
}

impl Findings {
    pub(super) fn worst_ratio(&self) -> f64 {
        self.worst.as_ref().map_or(0.0, |w| w.ratio)
    }

    pub(super) fn within(&self, tolerance: f64) -> bool {
        self.worst_ratio() <= 1.0 + tolerance
    }
}

impl RatioBuffer {
    pub(super) fn new(set: &LimitSet) -> Self {
        RatioBuffer {
            values: set.iter().map(|c| vec![0.0; c.components()]).collect(),
        }
    }

    /// `value/limit` of every component of every constraint at `state` (as
    /// [`LimitSet::ratios`], without allocating).
    pub(super) fn ratios(&mut self, set: &LimitSet, state: &State<'_>) -> &[Vec<f64>] {
        for (c, v) in set.iter().zip(self.values.iter_mut()) {
            c.values(state, v);
            for (i, x) in v.iter_mut().enumerate() {
                *x = c.ratio(*x, i);
            }
        }
        &self.values
    }
}

/// Raises the maxima `max` and the `worst` by `ratios` (per constraint of `set`) at `s`; calls
/// `each(source, component, ratio)` for every value.
pub(super) fn observe(
    (max, worst): (&mut LimitRatios, &mut Option<Worst>),
    set: &LimitSet,
    s: f64,
    ratios: &[Vec<f64>],
    mut each: impl FnMut(usize, usize, f64),
) {
    max.observe_ratios(ratios);
    for (source, values) in ratios.iter().enumerate() {
        for (i, &r) in values.iter().enumerate() {
            each(source, i, r);
            if worst.as_ref().is_none_or(|w| r > w.ratio) {
                let c = set.get(source);
                match worst {
                    // the same limit again (the usual case): no new name
                    Some(w) if w.limit == c.kind() && w.component == i => (w.s, w.ratio) = (s, r),
                    _ => {
                        *worst = Some(Worst {
                            s,
                            limit: c.kind(),
                            component: i,
                            name: c.component_name(i),
                            ratio: r,
                        })
                    }
                }
            }
        }
    }
}

impl<'a> Run<'a> {
    /// The exact model on both sides of every grid point.
    pub(super) fn check_grid(&self, p: &Profile) -> Findings {
        let set = self.set();
        let intervals = p.intervals();
        let mut found = Findings {
            ratios: LimitRatios::zeros(set),
            worst: None,
            rows: Vec::new(),
            splits: Vec::new(),
            end_excess: vec![0.0; intervals],
            differences: DifferenceRatios::default(),
            interior: Vec::new(),
        };
        let rows_kind: Vec<bool> = set.iter().map(|c| c.has_rows()).collect();
        let mut motion = Motion::new(self.samples.dof);
        let mut buffer = RatioBuffer::new(set);
        let mut hits = Vec::new();
        for k in 0..=intervals {
            let b = p.b()[k];
            let bits = p.s()[k].to_bits();
            hits.clear();
            for side in [k.checked_sub(1), (k < intervals).then_some(k)]
                .into_iter()
                .flatten()
            {
                let a = p.a()[side];
                self.coefficients
                    .motion(&self.samples, (k, side < k), a, b, &mut motion);
                let ratios = buffer.ratios(set, &motion.state(&self.samples, k, a, b));
                let excess = &mut found.end_excess[side];
                let target = (&mut found.ratios, &mut found.worst);
                observe(target, set, p.s()[k], ratios, |source, i, r| {
                    if rows_kind[source] && r > 1.0 - ROW_MARGIN {
                        hits.push((bits, source, i));
                    }
                    *excess = excess.max(r - 1.0);
                });
            }
            hits.sort_unstable();
            hits.dedup();
            found.rows.extend_from_slice(&hits);
        }
        found
    }
    /// The exact model at every sample: intervals whose interior exceeds a limit are split.
    pub(super) fn check_samples(&self, sol: &Solution, tr: &Trajectory, found: &mut Findings) {
        let set = self.set();
        let p = sol.profile();
        let intervals = p.intervals();
        let mut excess = vec![0.0f64; intervals];
        let mut buffer = RatioBuffer::new(set);
        // the midpoints too, exactly from the samples, for kinds capped only at the grid
        // points (the others have their rows there): a velocity bulges most there, and the
        // output rate may not sample an interval near it
        let capped: Vec<usize> = (0..set.len()).filter(|&j| set.get(j).has_caps()).collect();
        let mut motion = Motion::new(self.samples.dof);
        // the other kinds' ratios stay 0 (below any observed)
        let mut ratios: Vec<Vec<f64>> = set.iter().map(|c| vec![0.0; c.components()]).collect();
        for (k, e) in excess.iter_mut().enumerate().filter(|_| !capped.is_empty()) {
            let (a, b) = (p.a()[k], p.b_mid(k));
            let state = midpoint_state(&self.samples, k, a, b, &mut motion);
            for &j in &capped {
                let c = set.get(j);
                c.values(&state, &mut ratios[j]);
                for (i, x) in ratios[j].iter_mut().enumerate() {
                    *x = c.ratio(*x, i);
                }
            }
            let target = (&mut found.ratios, &mut found.worst);
            observe(target, set, state.s, &ratios, |_, _, r| *e = e.max(r - 1.0));
        }
        for j in 0..tr.len() {
            let k = p.s().partition_point(|&s| s <= tr.s[j]).clamp(1, intervals) - 1;
            let ratios = buffer.ratios(set, &tr.state(j));
            let target = (&mut found.ratios, &mut found.worst);
            observe(target, set, tr.s[j], ratios, |_, _, r| {
                excess[k] = excess[k].max(r - 1.0);
            });
        }
        let trigger = SPLIT_AT * self.guarantee.tolerance;
        found.splits = excess
            .into_iter()
            .enumerate()
            .filter(|(_, e)| *e > trigger)
            .collect();
    }
    /// Every check past the grid's: the output samples (and midpoints), every interval's
    /// interior between its checked points, and the controller's differences of the samples.
    pub(super) fn check_all(
        &self,
        sol: &Solution,
        tr: &Trajectory,
        found: &mut Findings,
    ) -> Result<()> {
        self.check_samples(sol, tr, found);
        self.check_interiors(sol, found)?;
        self.check_differences(sol, tr, found);
        Ok(())
    }
    /// Adds the rows `found` asks for; returns how many are new.
    pub(super) fn add_rows(&mut self, found: &mut Findings) -> usize {
        self.exact.add(std::mem::take(&mut found.rows))
    }
}

/// The exact state at the midpoint of interval k of `samples` for `(a, b̂)` (b is linear on
/// the interval, so `b = b̂` there), with `motion` as its buffers.
pub(super) fn midpoint_state<'a>(
    samples: &'a PathSamples,
    k: usize,
    a: f64,
    b: f64,
    motion: &'a mut Motion,
) -> State<'a> {
    let v = b.max(0.0).sqrt();
    let (dq, ddq) = (samples.mid_dq.at(k), samples.mid_ddq.at(k));
    let (m, c, g) = (samples.m.at(k), samples.c.at(k), samples.g.at(k));
    for i in 0..dq.len() {
        motion.qd[i] = dq[i] * v;
        motion.qdd[i] = dq[i] * a + ddq[i] * b;
        motion.tau[i] = m[i] * a + c[i] * b + g[i];
    }
    if let Some(d) = samples.d.as_ref() {
        for (tau, d) in motion.tau.iter_mut().zip(d.at(k)) {
            *tau += d * v;
        }
    }
    State {
        s: samples.s_mid[k],
        b,
        sd: v,
        sdd: a,
        q: samples.mid_q.at(k),
        qd: &motion.qd,
        qdd: &motion.qdd,
        tau: &motion.tau,
    }
}
