//! The grid `0 = s₀ < … < s_N = 1` of formulation §2, with the path's features (knots, turning
//! points) put on it before the first solve (formulation §2.6).

use crate::error::{check_finite, Error, Result};
use crate::model::path::features::{FeatureKind, PathFeature};

/// Largest grid accepted: beyond this the problem no longer fits a sensible memory budget.
pub const MAX_GRID_POINTS: usize = 10_000_001;

/// A grid point closer than this fraction of its interval's width to a path feature moves
/// onto the feature (a sliver interval beside it would only cost conditioning).
pub const FEATURE_SNAP: f64 = 0.05;

/// Path features closer than this fraction of the narrowest of the grid interval there and
/// their path pieces share one grid point: a narrower interval makes `a = Δb/(2Δs)` amplify
/// the solver's round-off in `b` (on issue 21's UR5 Hermite path, an interval 10⁻⁶ wide in a
/// grid of 10⁻³ fails the solver's check, one 10⁻⁵ wide passes).
pub const FEATURE_MERGE: f64 = 0.01;

/// A turning point's path piece (its spline segment's width on either side) is cut into this
/// many grid intervals where the grid is coarser than that: `q'ᵢ` is curved there and its row
/// changes sign (formulation §2.6).
pub const TURN_SPLITS: usize = 8;

/// The grid `0 = s₀ < s₁ < … < s_N = 1` of formulation §2.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    points: Vec<f64>,
}

impl Grid {
    /// `n_points` uniformly spaced points (N + 1 = `n_points`).
    pub fn uniform(n_points: usize) -> Result<Self> {
        check_grid_size(n_points)?;
        let n = (n_points - 1) as f64;
        Ok(Grid {
            points: (0..n_points).map(|k| k as f64 / n).collect(),
        })
    }

    /// A grid from explicit points: strictly increasing from 0 to 1.
    pub fn from_points(points: Vec<f64>) -> Result<Self> {
        check_grid_size(points.len())?;
        check_finite("grid.points", &points)?;
        let (first, last) = (points[0], points[points.len() - 1]);
        if first != 0.0 || last != 1.0 {
            return Err(Error::invalid(
                "grid.points",
                format!("must run from 0 to 1, got {first} … {last}"),
            ));
        }
        if let Some(k) = points.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                format!("grid.points[{}]", k + 1),
                format!(
                    "must be strictly increasing: {} follows {}",
                    points[k + 1],
                    points[k]
                ),
            ));
        }
        Ok(Grid { points })
    }

    /// The grid points `s_k`.
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    /// Number of intervals N.
    pub fn intervals(&self) -> usize {
        self.points.len() - 1
    }

    /// Width of the interval holding `s`.
    fn spacing_at(&self, s: f64) -> f64 {
        let p = &self.points;
        let k = p.partition_point(|x| *x <= s).clamp(1, p.len() - 1);
        p[k] - p[k - 1]
    }

    /// The features inside `(0, 1)` in order of `s`, those closer than [`FEATURE_MERGE`] of the
    /// narrowest of the grid interval there and their path pieces made one (formulation §2.6):
    /// two joints' turning points a rounding apart would otherwise leave a sliver interval,
    /// whose `s̈ = Δb/(2Δs)` amplifies the solver's round-off past its check. A group keeps
    /// its knot or kink if it has one, else its first feature, and the narrowest width.
    fn merged(&self, features: &[PathFeature]) -> Vec<PathFeature> {
        let mut sorted: Vec<PathFeature> = features
            .iter()
            .filter(|f| f.s > 0.0 && f.s < 1.0)
            .copied()
            .collect();
        sorted.sort_by(|a, b| a.s.total_cmp(&b.s));
        let is_turn = |f: &PathFeature| matches!(f.kind, FeatureKind::TurningPoint { .. });
        let mut out: Vec<PathFeature> = Vec::with_capacity(sorted.len());
        for (i, &f) in sorted.iter().enumerate() {
            let before = out.len().checked_sub(2).map_or(0.0, |j| out[j].s);
            let after = sorted.get(i + 1).map_or(1.0, |g| g.s);
            let Some(last) = out.last_mut() else {
                out.push(f);
                continue;
            };
            // the intervals the group leaves beside it bound the scale too
            let beside = (last.s - before).min(after - f.s);
            let scale = self
                .spacing_at(f.s)
                .min(last.width)
                .min(f.width)
                .min(beside);
            if f.s - last.s >= FEATURE_MERGE * scale {
                out.push(f);
                continue;
            }
            let width = last.width.min(f.width);
            if is_turn(last) && !is_turn(&f) {
                *last = f;
            }
            last.width = width;
        }
        out
    }

    /// This grid with a point on every feature inside `(0, 1)` and [`TURN_SPLITS`] more on each
    /// side of a turning point narrower than the grid (formulation §2.6); features closer than
    /// [`FEATURE_MERGE`] share a point ([`Grid::merged`]), and a grid point within
    /// [`FEATURE_SNAP`] of its interval from a feature moves onto it. More than `budget`
    /// points is an error naming the narrowest feature and the grid size needed.
    pub fn with_features(&self, features: &[PathFeature], budget: usize) -> Result<Grid> {
        let features = &self.merged(features);
        let feats: Vec<f64> = features.iter().map(|f| f.s).collect();
        if feats.is_empty() {
            return Ok(self.clone());
        }
        let mut p = self.points.clone();
        for f in features {
            let step = f.width / TURN_SPLITS as f64;
            let turn = matches!(f.kind, FeatureKind::TurningPoint { .. });
            if turn && step < self.spacing_at(f.s) {
                let offsets = (1..=TURN_SPLITS).flat_map(|j| [-1.0, 1.0].map(|d| d * j as f64));
                p.extend(offsets.map(|d| f.s + d * step));
            }
        }
        p.retain(|x| *x > 0.0 && *x < 1.0);
        p.extend([0.0, 1.0]);
        p.sort_by(f64::total_cmp);
        p.dedup();
        let p = &p;
        let near_feature = |k: usize| {
            let w = (p[k] - p[k - 1]).min(p[k + 1] - p[k]);
            let i = feats.partition_point(|f| *f < p[k]);
            let gap = |f: Option<&f64>| f.map_or(f64::INFINITY, |f| (f - p[k]).abs());
            gap(feats.get(i)).min(gap(i.checked_sub(1).and_then(|i| feats.get(i))))
                < FEATURE_SNAP * w
        };
        let mut points: Vec<f64> = (0..p.len())
            .filter(|&k| k == 0 || k == p.len() - 1 || !near_feature(k))
            .map(|k| p[k])
            .chain(feats.iter().copied())
            .collect();
        points.sort_by(f64::total_cmp);
        points.dedup();
        if points.len() > budget {
            let narrowest = features
                .iter()
                .min_by(|a, b| a.width.total_cmp(&b.width))
                .map_or(String::new(), |f| format!("; the narrowest is {f}"));
            return Err(Error::invalid(
                "grid.points",
                format!(
                    "the path has {} features the grid must see (knots, turning points, kinks{narrowest}): a point on each makes a grid of {} points, more than the budget of {budget} (the guaranteed mode's max_points). Raise the budget to {} or give fewer waypoints",
                    features.len(),
                    points.len(),
                    points.len()
                ),
            ));
        }
        Grid::from_points(points)
    }
}

fn check_grid_size(n_points: usize) -> Result<()> {
    if n_points < 2 {
        return Err(Error::invalid(
            "grid.points",
            format!("needs at least 2 points (one interval), got {n_points}"),
        ));
    }
    if n_points > MAX_GRID_POINTS {
        return Err(Error::invalid(
            "grid.points",
            format!("{n_points} points is more than the {MAX_GRID_POINTS} supported; 1001 is plenty for most paths"),
        ));
    }
    Ok(())
}
