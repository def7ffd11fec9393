//! `ctopp.JointSpline` and `ctopp.ToolPath`: the geometry q(s), s ∈ [0, 1]. Each keeps the
//! problem file's `[path]` section its keywords make, and is built (and checked against the
//! robot when a Problem is made) by the problem file's own builders.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ctopp::{JointPath, JointSplinePath, ToolPath};
use ctopp_cli::problem_file::{self as file, PathSection};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array1, fixed, optional_vector, rows};
use crate::errors::{anyhow_to_py, invalid, to_py};

/// A joint-space path (the problem file's `kind = "waypoints"`): a C² cubic spline through
/// `waypoints` (a (k, dof) array), a C⁴ quintic with `spline="quintic"` (its jerk does not jump
/// at the knots), or a C¹ cubic Hermite spline with `velocities`, with exact first, second and
/// third derivatives in s.
///
/// `knots` (k strictly increasing values, any range, mapped onto [0, 1]) default to the
/// normalised cumulative chord length (repeated waypoints are then dropped, with a warning);
/// `ends` is "natural" (the default), "clamped" or "not-a-knot" (cubic only; a quintic's natural
/// ends are q''' = q'''' = 0, its clamped ones q' = q'' = 0); `velocities` (k rows of
/// dq/dknot) need `knots` and take no `ends`; `position_limits` is "error" (the default) or
/// "warn" for waypoints outside the robot's position limits.
#[pyclass(module = "ctopp", name = "JointSpline", frozen)]
pub struct PyJointSpline {
    pub(crate) section: PathSection,
    pub(crate) path: Arc<JointSplinePath>,
}

#[pymethods]
impl PyJointSpline {
    #[new]
    #[pyo3(signature = (waypoints, knots=None, ends=None, velocities=None, position_limits=None, *, spline=None))]
    fn new(
        py: Python<'_>,
        waypoints: Bound<'_, PyAny>,
        knots: Option<Bound<'_, PyAny>>,
        ends: Option<String>,
        velocities: Option<Bound<'_, PyAny>>,
        position_limits: Option<String>,
        spline: Option<String>,
    ) -> PyResult<Self> {
        let velocities = match velocities.filter(|v| !v.is_none()) {
            Some(v) => Some(rows(&v, "path.velocities")?),
            None => None,
        };
        Self::build(
            py,
            PathSection {
                kind: "waypoints".into(),
                waypoints: Some(rows(&waypoints, "path.waypoints")?),
                knots: optional_vector(knots.as_ref(), "path.knots")?,
                velocities,
                ends,
                spline,
                position_limits,
                ..PathSection::default()
            },
        )
    }

    /// The spline through the samples of a path CSV (the problem file's `file`): a header,
    /// then rows `s, q1, …, qn` with s strictly increasing.
    #[staticmethod]
    #[pyo3(signature = (file, *, ends=None, position_limits=None, spline=None))]
    fn from_csv(
        py: Python<'_>,
        file: PathBuf,
        ends: Option<String>,
        position_limits: Option<String>,
        spline: Option<String>,
    ) -> PyResult<Self> {
        let name = file
            .to_str()
            .ok_or_else(|| invalid("path.file", "must be a UTF-8 path"))?;
        Self::build(
            py,
            PathSection {
                kind: "waypoints".into(),
                file: Some(name.to_string()),
                ends,
                spline,
                position_limits,
                ..PathSection::default()
            },
        )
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

    /// The waypoints the spline passes through (after repeated ones were dropped), (k, dof).
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let k = self.path.knots().len();
        let flat: Vec<f64> = (0..k)
            .flat_map(|i| self.path.waypoint(i).to_vec())
            .collect();
        crate::convert::array2(py, &flat, self.path.dof())
    }

    /// What building the spline changed (dropped repeated waypoints); also issued as warnings.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.path.notes().to_vec()
    }

    /// (q, q', q'') at path parameter s, as three numpy arrays.
    fn eval<'py>(&self, py: Python<'py>, s: f64) -> PyResult<crate::convert::Triple<'py>> {
        eval_joint_path(py, self.path.as_ref(), s)
    }

    fn __repr__(&self) -> String {
        let kind = if self.section.velocities.is_some() {
            "Hermite".to_string()
        } else {
            format!(
                "{}, ends={:?}",
                self.section.spline.as_deref().unwrap_or("cubic"),
                self.section.ends.as_deref().unwrap_or("natural")
            )
        };
        format!(
            "JointSpline(<{} waypoints × {} joints>, {kind})",
            self.path.knots().len(),
            self.path.dof(),
        )
    }

    /// Pickles as its keywords (a CSV spline as its file, read again where it is unpickled).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let restore = py.import("ctopp")?.getattr("_restore_joint_spline")?;
        let state = section_state(py, &self.section)?;
        pyo3::types::PyTuple::new(
            py,
            [restore, pyo3::types::PyTuple::new(py, [state])?.into_any()],
        )
    }
}

impl PyJointSpline {
    /// The spline of `section` by the problem file's builder; its notes issued as warnings.
    fn build(py: Python<'_>, section: PathSection) -> PyResult<Self> {
        let path =
            file::spline_from_section(&section, Path::new("")).map_err(|e| anyhow_to_py(py, &e))?;
        crate::errors::warn_all(py, path.notes())?;
        Ok(PyJointSpline {
            section,
            path: Arc::new(path),
        })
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

/// The keywords of a section (its set fields) with its kind, to pickle a path.
fn section_state<'py>(py: Python<'py>, p: &PathSection) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", &p.kind)?;
    let vectors = [
        ("center", p.center),
        ("u", p.u),
        ("v", p.v),
        ("start", p.start),
        ("end", p.end),
        ("rpy", p.rpy),
        ("end_rpy", p.end_rpy),
    ];
    for (key, value) in vectors {
        if let Some(v) = value {
            d.set_item(key, v.to_vec())?;
        }
    }
    let numbers = [
        ("yaw", p.yaw),
        ("end_yaw", p.end_yaw),
        ("start_angle", p.start_angle),
        ("end_angle", p.end_angle),
    ];
    for (key, value) in numbers {
        if let Some(v) = value {
            d.set_item(key, v)?;
        }
    }
    let words = [
        ("ends", &p.ends),
        ("spline", &p.spline),
        ("position_limits", &p.position_limits),
        ("task", &p.task),
        ("file", &p.file),
    ];
    for (key, value) in words {
        if let Some(v) = value {
            d.set_item(key, v)?;
        }
    }
    if let Some(v) = &p.waypoints {
        d.set_item("waypoints", v.clone())?;
    }
    if let Some(v) = &p.velocities {
        d.set_item("velocities", v.clone())?;
    }
    if let Some(v) = &p.knots {
        d.set_item("knots", v.clone())?;
    }
    if let Some(v) = &p.ik_seed {
        d.set_item("ik_seed", v.clone())?;
    }
    Ok(d)
}

/// A Cartesian tool path (the problem file's `kind = "line" / "arc" / "ellipse"`), mapped to
/// joint space when a Problem is made: by the robot's closed-form IK for robots with tool
/// kinematics (the SCARA: position + yaw), or by numerical IK for URDF arms.
///
/// `ToolPath.ellipse(center, u, v)` (center + u cos 2πs + v sin 2πs),
/// `ToolPath.arc(center, u, v, start_angle, end_angle)` (a circle arc: u, v orthogonal of equal
/// length) or `ToolPath.line(start, end)`. Orientation: `yaw` (default 0), going linearly to
/// `end_yaw` on a line; for URDF arms `rpy` (required for the full pose task, slerped to
/// `end_rpy`), or `yaw`/`end_yaw` with `task="position_yaw"`, none with `task="position"`;
/// `ik_seed` (required on URDF arms) picks the IK branch; `position_limits` "error"/"warn".
#[pyclass(module = "ctopp", name = "ToolPath", frozen)]
pub struct PyToolPath {
    pub(crate) section: PathSection,
    /// The (x, y, z, yaw) path when the keywords are a SCARA path's (none of the URDF ones).
    pub(crate) path: Option<Arc<dyn ToolPath>>,
}

/// The URDF-only keywords of a tool path, shared by the three kinds.
struct UrdfKeys {
    rpy: Option<[f64; 3]>,
    end_rpy: Option<[f64; 3]>,
    ik_seed: Option<Vec<f64>>,
    task: Option<String>,
    position_limits: Option<String>,
}

#[pymethods]
impl PyToolPath {
    /// The full ellipse center + u cos 2πs + v sin 2πs (u, v independent).
    #[staticmethod]
    #[pyo3(signature = (center, u, v, yaw=None, *, end_yaw=None, rpy=None, end_rpy=None, ik_seed=None, task=None, position_limits=None))]
    #[allow(clippy::too_many_arguments)]
    fn ellipse(
        py: Python<'_>,
        center: Bound<'_, PyAny>,
        u: Bound<'_, PyAny>,
        v: Bound<'_, PyAny>,
        yaw: Option<f64>,
        end_yaw: Option<f64>,
        rpy: Option<Bound<'_, PyAny>>,
        end_rpy: Option<Bound<'_, PyAny>>,
        ik_seed: Option<Bound<'_, PyAny>>,
        task: Option<String>,
        position_limits: Option<String>,
    ) -> PyResult<Self> {
        let section = PathSection {
            kind: "ellipse".into(),
            center: Some(fixed::<3>(&center, "path.center")?),
            u: Some(fixed::<3>(&u, "path.u")?),
            v: Some(fixed::<3>(&v, "path.v")?),
            yaw,
            end_yaw,
            ..PathSection::default()
        };
        let keys = urdf_keys(rpy, end_rpy, ik_seed, task, position_limits)?;
        Self::build(py, section, keys)
    }

    /// A circle arc center + u cos θ + v sin θ, θ from start_angle to end_angle (radians); u
    /// and v orthogonal of equal length (the radius).
    #[staticmethod]
    #[pyo3(signature = (center, u, v, start_angle, end_angle, yaw=None, *, end_yaw=None, rpy=None, end_rpy=None, ik_seed=None, task=None, position_limits=None))]
    #[allow(clippy::too_many_arguments)]
    fn arc(
        py: Python<'_>,
        center: Bound<'_, PyAny>,
        u: Bound<'_, PyAny>,
        v: Bound<'_, PyAny>,
        start_angle: f64,
        end_angle: f64,
        yaw: Option<f64>,
        end_yaw: Option<f64>,
        rpy: Option<Bound<'_, PyAny>>,
        end_rpy: Option<Bound<'_, PyAny>>,
        ik_seed: Option<Bound<'_, PyAny>>,
        task: Option<String>,
        position_limits: Option<String>,
    ) -> PyResult<Self> {
        let section = PathSection {
            kind: "arc".into(),
            center: Some(fixed::<3>(&center, "path.center")?),
            u: Some(fixed::<3>(&u, "path.u")?),
            v: Some(fixed::<3>(&v, "path.v")?),
            start_angle: Some(start_angle),
            end_angle: Some(end_angle),
            yaw,
            end_yaw,
            ..PathSection::default()
        };
        let keys = urdf_keys(rpy, end_rpy, ik_seed, task, position_limits)?;
        Self::build(py, section, keys)
    }

    /// The straight segment from start to end, yaw going linearly from `yaw` to `end_yaw`
    /// (default: constant yaw).
    #[staticmethod]
    #[pyo3(signature = (start, end, yaw=None, end_yaw=None, *, rpy=None, end_rpy=None, ik_seed=None, task=None, position_limits=None))]
    #[allow(clippy::too_many_arguments)]
    fn line(
        py: Python<'_>,
        start: Bound<'_, PyAny>,
        end: Bound<'_, PyAny>,
        yaw: Option<f64>,
        end_yaw: Option<f64>,
        rpy: Option<Bound<'_, PyAny>>,
        end_rpy: Option<Bound<'_, PyAny>>,
        ik_seed: Option<Bound<'_, PyAny>>,
        task: Option<String>,
        position_limits: Option<String>,
    ) -> PyResult<Self> {
        let section = PathSection {
            kind: "line".into(),
            start: Some(fixed::<3>(&start, "path.start")?),
            end: Some(fixed::<3>(&end, "path.end")?),
            yaw,
            end_yaw,
            ..PathSection::default()
        };
        let keys = urdf_keys(rpy, end_rpy, ik_seed, task, position_limits)?;
        Self::build(py, section, keys)
    }

    /// "ellipse", "arc" or "line".
    #[getter]
    fn kind(&self) -> &str {
        &self.section.kind
    }

    /// (pose, pose', pose'') at s: each (x, y, z, yaw) as a numpy array (SCARA tool paths).
    fn sample<'py>(&self, py: Python<'py>, s: f64) -> PyResult<crate::convert::Triple<'py>> {
        let path = self.path.as_ref().ok_or_else(|| {
            invalid(
                "path",
                "this tool path has URDF keywords (rpy, end_rpy, ik_seed, task, position_limits): it is a pose path of a URDF arm, sampled through Problem.path_eval",
            )
        })?;
        let x = path.sample(s);
        Ok((
            array1(py, x.pose.as_slice()),
            array1(py, x.d.as_slice()),
            array1(py, x.dd.as_slice()),
        ))
    }

    fn __repr__(&self) -> String {
        format!("ToolPath.{}(...)", self.kind())
    }

    /// Pickles as its keywords.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let restore = py.import("ctopp")?.getattr("_restore_tool_path")?;
        let state = section_state(py, &self.section)?;
        pyo3::types::PyTuple::new(
            py,
            [restore, pyo3::types::PyTuple::new(py, [state])?.into_any()],
        )
    }
}

/// The URDF-only keywords, converted with the problem file's field names in errors.
fn urdf_keys(
    rpy: Option<Bound<'_, PyAny>>,
    end_rpy: Option<Bound<'_, PyAny>>,
    ik_seed: Option<Bound<'_, PyAny>>,
    task: Option<String>,
    position_limits: Option<String>,
) -> PyResult<UrdfKeys> {
    let three = |v: Option<Bound<'_, PyAny>>, field: &str| -> PyResult<Option<[f64; 3]>> {
        v.filter(|v| !v.is_none())
            .map(|v| fixed::<3>(&v, field))
            .transpose()
    };
    Ok(UrdfKeys {
        rpy: three(rpy, "path.rpy")?,
        end_rpy: three(end_rpy, "path.end_rpy")?,
        ik_seed: optional_vector(ik_seed.as_ref(), "path.ik_seed")?,
        task,
        position_limits,
    })
}

impl PyToolPath {
    /// Checks the section as the problem file does: by the SCARA tool-path builder when it has
    /// no URDF keywords, else its geometry now and the rest when a Problem gives the arm.
    fn build(py: Python<'_>, mut section: PathSection, keys: UrdfKeys) -> PyResult<Self> {
        let urdf = keys.rpy.is_some()
            || keys.end_rpy.is_some()
            || keys.ik_seed.is_some()
            || keys.task.is_some()
            || keys.position_limits.is_some();
        section.rpy = keys.rpy;
        section.end_rpy = keys.end_rpy;
        section.ik_seed = keys.ik_seed;
        section.task = keys.task;
        section.position_limits = keys.position_limits;
        let path = if urdf {
            file::position_curve(&section).map_err(|e| anyhow_to_py(py, &e))?;
            None
        } else {
            Some(file::build_tool_path(&section).map_err(|e| anyhow_to_py(py, &e))?)
        };
        Ok(PyToolPath { section, path })
    }
}
