//! `ctopp.JointSpline` and `ctopp.ToolPath`: the geometry q(s), s ∈ [0, 1].

use std::sync::Arc;

use ctopp::{EllipticArc, JointPath, JointSplinePath, Line, SplineEnds, ToolPath};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{array1, fixed, optional_vector, rows};
use crate::errors::to_py;

/// A joint-space path: a C² cubic spline through `waypoints` (a (k, dof) array), with exact
/// first and second derivatives in s.
///
/// `knots` (k increasing values from 0 to 1) default to the normalised cumulative chord length;
/// `ends` is "natural" (zero second derivative at both ends, scipy's bc_type="natural") or
/// "clamped" (zero first derivative, so the robot starts and stops along the path at rest in
/// every joint).
#[pyclass(module = "ctopp", name = "JointSpline", frozen)]
pub struct PyJointSpline {
    waypoints: Vec<Vec<f64>>,
    knots: Option<Vec<f64>>,
    ends: String,
    pub(crate) path: Arc<JointSplinePath>,
}

#[pymethods]
impl PyJointSpline {
    #[new]
    #[pyo3(signature = (waypoints, knots=None, ends="natural"))]
    fn new(
        py: Python<'_>,
        waypoints: Bound<'_, PyAny>,
        knots: Option<Bound<'_, PyAny>>,
        ends: &str,
    ) -> PyResult<Self> {
        let waypoints = rows(&waypoints, "path.waypoints")?;
        let knots = optional_vector(knots.as_ref(), "path.knots")?;
        let spline_ends = SplineEnds::parse(ends).map_err(|e| to_py(py, &e))?;
        let path = JointSplinePath::through(&waypoints, knots.as_deref(), spline_ends)
            .map_err(|e| to_py(py, &e))?;
        Ok(PyJointSpline {
            waypoints,
            knots,
            ends: ends.to_string(),
            path: Arc::new(path),
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.path.dof()
    }

    /// The knots s_k of the waypoints.
    #[getter]
    fn knots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.path.knots())
    }

    /// The waypoints, a (k, dof) array.
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let flat: Vec<f64> = self.waypoints.iter().flatten().copied().collect();
        crate::convert::array2(py, &flat, self.path.dof())
    }

    /// (q, q', q'') at path parameter s, as three numpy arrays.
    fn eval<'py>(&self, py: Python<'py>, s: f64) -> PyResult<crate::convert::Triple<'py>> {
        eval_joint_path(py, self.path.as_ref(), s)
    }

    fn __repr__(&self) -> String {
        format!(
            "JointSpline(<{} waypoints × {} joints>, ends={:?})",
            self.waypoints.len(),
            self.path.dof(),
            self.ends
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let class = py.get_type::<PyJointSpline>().into_any();
        let args = PyTuple::new(
            py,
            [
                self.waypoints.clone().into_pyobject(py)?.into_any(),
                self.knots.clone().into_pyobject(py)?.into_any(),
                self.ends.clone().into_pyobject(py)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [class, args.into_any()])
    }
}

/// (q, q', q'') of any joint path at `s`.
pub(crate) fn eval_joint_path<'py>(
    py: Python<'py>,
    path: &dyn JointPath,
    s: f64,
) -> PyResult<crate::convert::Triple<'py>> {
    let n = path.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(s, &mut q, &mut dq, &mut ddq)
        .map_err(|e| to_py(py, &e))?;
    Ok((array1(py, &q), array1(py, &dq), array1(py, &ddq)))
}

/// What a tool path was made from (kept to pickle it).
#[derive(Clone)]
enum ToolSpec {
    Ellipse {
        center: [f64; 3],
        u: [f64; 3],
        v: [f64; 3],
        yaw: f64,
    },
    Arc {
        center: [f64; 3],
        u: [f64; 3],
        v: [f64; 3],
        start_angle: f64,
        end_angle: f64,
        yaw: f64,
    },
    Line {
        start: [f64; 3],
        end: [f64; 3],
        yaw: f64,
        end_yaw: f64,
    },
}

/// A tool path in position + yaw (x, y, z, φ) for robots with tool kinematics (the SCARA),
/// mapped to joint space by inverse kinematics when a Problem is made.
///
/// Make one with `ToolPath.ellipse(center, u, v, yaw=0)` (center + u cos 2πs + v sin 2πs),
/// `ToolPath.arc(center, u, v, start_angle, end_angle, yaw=0)` (a circle arc: u, v orthogonal
/// of equal length) or `ToolPath.line(start, end, yaw=0, end_yaw=None)`.
#[pyclass(module = "ctopp", name = "ToolPath", frozen)]
pub struct PyToolPath {
    spec: ToolSpec,
    pub(crate) path: Arc<dyn ToolPath>,
}

#[pymethods]
impl PyToolPath {
    /// The full ellipse center + u cos 2πs + v sin 2πs at constant yaw (u, v independent).
    #[staticmethod]
    #[pyo3(signature = (center, u, v, yaw=0.0))]
    fn ellipse(
        center: Bound<'_, PyAny>,
        u: Bound<'_, PyAny>,
        v: Bound<'_, PyAny>,
        yaw: f64,
    ) -> PyResult<Self> {
        Self::build(ToolSpec::Ellipse {
            center: fixed::<3>(&center, "path.center")?,
            u: fixed::<3>(&u, "path.u")?,
            v: fixed::<3>(&v, "path.v")?,
            yaw,
        })
    }

    /// A circle arc center + u cos θ + v sin θ, θ from start_angle to end_angle (radians), at
    /// constant yaw; u and v orthogonal of equal length (the radius).
    #[staticmethod]
    #[pyo3(signature = (center, u, v, start_angle, end_angle, yaw=0.0))]
    fn arc(
        center: Bound<'_, PyAny>,
        u: Bound<'_, PyAny>,
        v: Bound<'_, PyAny>,
        start_angle: f64,
        end_angle: f64,
        yaw: f64,
    ) -> PyResult<Self> {
        Self::build(ToolSpec::Arc {
            center: fixed::<3>(&center, "path.center")?,
            u: fixed::<3>(&u, "path.u")?,
            v: fixed::<3>(&v, "path.v")?,
            start_angle,
            end_angle,
            yaw,
        })
    }

    /// The straight segment from start to end, yaw going linearly from `yaw` to `end_yaw`
    /// (default: constant yaw).
    #[staticmethod]
    #[pyo3(signature = (start, end, yaw=0.0, end_yaw=None))]
    fn line(
        start: Bound<'_, PyAny>,
        end: Bound<'_, PyAny>,
        yaw: f64,
        end_yaw: Option<f64>,
    ) -> PyResult<Self> {
        Self::build(ToolSpec::Line {
            start: fixed::<3>(&start, "path.start")?,
            end: fixed::<3>(&end, "path.end")?,
            yaw,
            end_yaw: end_yaw.unwrap_or(yaw),
        })
    }

    /// "ellipse", "arc" or "line".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.spec {
            ToolSpec::Ellipse { .. } => "ellipse",
            ToolSpec::Arc { .. } => "arc",
            ToolSpec::Line { .. } => "line",
        }
    }

    /// (pose, pose', pose'') at s: each (x, y, z, yaw) as a numpy array.
    fn sample<'py>(&self, py: Python<'py>, s: f64) -> crate::convert::Triple<'py> {
        let x = self.path.sample(s);
        (
            array1(py, x.pose.as_slice()),
            array1(py, x.d.as_slice()),
            array1(py, x.dd.as_slice()),
        )
    }

    fn __repr__(&self) -> String {
        format!("ToolPath.{}(...)", self.kind())
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("kind", self.kind())?;
        match &self.spec {
            ToolSpec::Ellipse { center, u, v, yaw } => {
                state.set_item("center", center.to_vec())?;
                state.set_item("u", u.to_vec())?;
                state.set_item("v", v.to_vec())?;
                state.set_item("yaw", yaw)?;
            }
            ToolSpec::Arc {
                center,
                u,
                v,
                start_angle,
                end_angle,
                yaw,
            } => {
                state.set_item("center", center.to_vec())?;
                state.set_item("u", u.to_vec())?;
                state.set_item("v", v.to_vec())?;
                state.set_item("start_angle", start_angle)?;
                state.set_item("end_angle", end_angle)?;
                state.set_item("yaw", yaw)?;
            }
            ToolSpec::Line {
                start,
                end,
                yaw,
                end_yaw,
            } => {
                state.set_item("start", start.to_vec())?;
                state.set_item("end", end.to_vec())?;
                state.set_item("yaw", yaw)?;
                state.set_item("end_yaw", end_yaw)?;
            }
        }
        let restore = py.import("ctopp")?.getattr("_restore_tool_path")?;
        PyTuple::new(py, [restore, PyTuple::new(py, [state])?.into_any()])
    }
}

impl PyToolPath {
    fn build(spec: ToolSpec) -> PyResult<Self> {
        let made: ctopp::Result<Arc<dyn ToolPath>> = match &spec {
            ToolSpec::Ellipse { center, u, v, yaw } => {
                EllipticArc::ellipse(*center, *u, *v, *yaw).map(|p| Arc::new(p) as _)
            }
            ToolSpec::Arc {
                center,
                u,
                v,
                start_angle,
                end_angle,
                yaw,
            } => EllipticArc::circle_arc(*center, *u, *v, *start_angle, *end_angle, *yaw)
                .map(|p| Arc::new(p) as _),
            ToolSpec::Line {
                start,
                end,
                yaw,
                end_yaw,
            } => Line::new(*start, *end, *yaw, *end_yaw).map(|p| Arc::new(p) as _),
        };
        let path = Python::attach(|py| made.map_err(|e| to_py(py, &e)))?;
        Ok(PyToolPath { spec, path })
    }
}
