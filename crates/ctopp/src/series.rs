//! Per-point, per-joint data: one joint vector for each of a sequence of points, stored
//! row-major, so that code asks for "point k" or "joint i" instead of doing `k * n + i`.

/// A sequence of joint vectors (`dof` values per point), e.g. `q` at every grid point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointSeries {
    dof: usize,
    values: Vec<f64>,
}

impl JointSeries {
    /// `points` joint vectors of zeros.
    pub fn zeros(points: usize, dof: usize) -> Self {
        JointSeries {
            dof,
            values: vec![0.0; points * dof],
        }
    }

    /// An empty series with room for `points` joint vectors.
    pub fn with_capacity(points: usize, dof: usize) -> Self {
        JointSeries {
            dof,
            values: Vec::with_capacity(points * dof),
        }
    }

    /// Appends one joint vector (`values.len()` must be `dof`).
    pub fn push(&mut self, values: &[f64]) {
        debug_assert_eq!(values.len(), self.dof);
        self.values.extend_from_slice(values);
    }

    /// Number of joints per point.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.dof).unwrap_or(0)
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The joint vector at point `k`.
    pub fn at(&self, k: usize) -> &[f64] {
        &self.values[k * self.dof..(k + 1) * self.dof]
    }

    /// The joint vector at point `k`, writable.
    pub fn at_mut(&mut self, k: usize) -> &mut [f64] {
        &mut self.values[k * self.dof..(k + 1) * self.dof]
    }

    /// Joint `i`'s values over all points.
    pub fn joint(&self, i: usize) -> Vec<f64> {
        self.values
            .iter()
            .skip(i)
            .step_by(self.dof)
            .copied()
            .collect()
    }

    /// The joint vectors in order.
    pub fn iter(&self) -> impl Iterator<Item = &[f64]> {
        self.values.chunks_exact(self.dof.max(1))
    }

    /// All values, point after point.
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }
}
