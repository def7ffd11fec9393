//! `ctopp.Robot`: the built-in SCARA, URDF arms, and robots whose inverse dynamics is a Python
//! function (the [`CallbackRobot`]).

use std::sync::{Arc, Mutex};

use ctopp::model::robot::{JointInfo, JointKind};
use ctopp::{KinematicRobot, Robot, Scara, ScaraParams, UrdfOptions, UrdfRobot};
use ctopp_cli::problem_file::{Gravity, RobotSection};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{array1, fixed, optional_vector, vector};
use crate::errors::{anyhow_to_py, invalid, to_py};

/// Largest number of joints of a callback robot (a bound on what an input allocates).
const MAX_CALLBACK_DOF: usize = 1000;

/// A robot model: what the solver needs is its inverse dynamics τ = ID(q, q̇, q̈).
///
/// Make one with `Robot.scara(...)` (the built-in SCARA), `Robot.urdf(file, ...)` (a serial
/// arm from a URDF), `Robot.kinematic(dof)` (joints without dynamics) or `Robot.from_inverse_dynamics(fn, dof)` (any Python dynamics, e.g. a
/// Pinocchio `rnea` call). Robots are immutable and pickle (a callback robot only when its
/// function does).
#[pyclass(module = "ctopp", name = "Robot", frozen)]
pub struct PyRobot {
    pub(crate) spec: RobotSpec,
}

/// What a robot was made from (kept to pickle it) and its model.
pub(crate) enum RobotSpec {
    Scara {
        params: ScaraParams,
        model: Arc<Scara>,
    },
    Urdf {
        /// The URDF text itself, so that a pickled robot needs no file where it is unpickled.
        text: String,
        file: String,
        options: UrdfOptions,
        /// Viscous friction coefficients given with `viscous=` (the problem file's key).
        viscous: Option<Vec<f64>>,
        model: Arc<UrdfRobot>,
    },
    Callback {
        function: Py<PyAny>,
        joints: Vec<JointInfo>,
    },
    /// `[robot] model = "kinematic"`: its `joints` and `joint_names` keys as given.
    Kinematic {
        joints: Option<i64>,
        joint_names: Option<Vec<String>>,
        model: Arc<KinematicRobot>,
    },
}

impl PyRobot {
    /// The model to solve with. A callback robot is made afresh each time, so that each solve
    /// records its own callback error (see [`CallbackRobot`]).
    pub(crate) fn model(&self, py: Python<'_>) -> (Arc<dyn Robot>, Option<Arc<CallbackRobot>>) {
        match &self.spec {
            RobotSpec::Scara { model, .. } => (model.clone(), None),
            RobotSpec::Urdf { model, .. } => (model.clone(), None),
            RobotSpec::Kinematic { model, .. } => (model.clone(), None),
            RobotSpec::Callback { function, joints } => {
                let robot = Arc::new(CallbackRobot {
                    function: function.clone_ref(py),
                    joints: joints.clone(),
                    error: Mutex::new(None),
                });
                (robot.clone(), Some(robot))
            }
        }
    }

    pub(crate) fn joints(&self) -> Vec<JointInfo> {
        match &self.spec {
            RobotSpec::Scara { model, .. } => model.joints(),
            RobotSpec::Urdf { model, .. } => model.joints(),
            RobotSpec::Kinematic { model, .. } => model.joints(),
            RobotSpec::Callback { joints, .. } => joints.clone(),
        }
    }

    /// True for robots whose dynamics is a Python function.
    pub(crate) fn is_callback(&self) -> bool {
        matches!(self.spec, RobotSpec::Callback { .. })
    }

    /// The URDF file a URDF robot was read from.
    pub(crate) fn urdf_file(&self) -> Option<std::path::PathBuf> {
        match &self.spec {
            RobotSpec::Urdf { file, .. } => Some(file.into()),
            _ => None,
        }
    }

    /// The URDF model of a URDF robot (for its Cartesian paths).
    pub(crate) fn urdf_model(&self) -> Option<Arc<UrdfRobot>> {
        match &self.spec {
            RobotSpec::Urdf { model, .. } => Some(model.clone()),
            _ => None,
        }
    }

    /// True for the URDF robots (whose model limits the CLI labels "URDF").
    pub(crate) fn is_urdf(&self) -> bool {
        matches!(self.spec, RobotSpec::Urdf { .. })
    }
}

#[pymethods]
impl PyRobot {
    /// The built-in 4-DOF SCARA (RRRP) with closed-form kinematics and dynamics.
    ///
    /// Every parameter defaults to the seed SCARA: lengths=(0.3, 0.2) m, l0=0.1 m,
    /// masses=(2.0, 1.5, 0.3, 0.5) kg, inertias (slender rods for links 1–2, then 0.001 and
    /// 0.0005 kg·m²), gravity=9.81 m/s² along −z, elbow=+1, stroke=(-0.1, 0.2) m and model
    /// effort limits effort=(8, 4, 1, 15) N·m/N (used when a Problem gives no torque limits);
    /// viscous=(0, 0, 0, 0) viscous friction per joint. Built by the problem file's `[robot]` builder.
    #[staticmethod]
    #[pyo3(signature = (*, lengths=None, l0=None, masses=None, inertias=None, gravity=None, elbow=None, stroke=None, viscous=None, effort=None))]
    #[allow(clippy::too_many_arguments)]
    fn scara(
        py: Python<'_>,
        lengths: Option<Bound<'_, PyAny>>,
        l0: Option<f64>,
        masses: Option<Bound<'_, PyAny>>,
        inertias: Option<Bound<'_, PyAny>>,
        gravity: Option<f64>,
        elbow: Option<f64>,
        stroke: Option<Bound<'_, PyAny>>,
        viscous: Option<Bound<'_, PyAny>>,
        effort: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let section = RobotSection {
            model: Some("scara".into()),
            lengths: lengths
                .map(|l| fixed::<2>(&l, "robot.lengths"))
                .transpose()?,
            l0,
            masses: masses.map(|m| fixed::<4>(&m, "robot.masses")).transpose()?,
            inertias: inertias
                .map(|i| fixed::<4>(&i, "robot.inertias"))
                .transpose()?,
            gravity: gravity.map(Gravity::Magnitude),
            elbow,
            stroke: stroke.map(|s| fixed::<2>(&s, "robot.stroke")).transpose()?,
            viscous: optional_vector(viscous.as_ref(), "robot.viscous")?,
            ..RobotSection::default()
        };
        let scara =
            ctopp_cli::problem_file::build_scara(&section).map_err(|e| anyhow_to_py(py, &e))?;
        let mut p = scara.params().clone();
        if let Some(e) = &effort {
            p.effort = fixed::<4>(e, "robot.effort")?;
        }
        Self::from_scara_params(p)
    }

    /// A robot without dynamics (the problem file's `model = "kinematic"`): `dof` joints (its
    /// `joints` key), or as many as `joint_names`; only joint, velocity and acceleration limits
    /// apply to it (no torque limits, no tool paths).
    #[staticmethod]
    #[pyo3(signature = (dof=None, joint_names=None))]
    fn kinematic(
        py: Python<'_>,
        dof: Option<i64>,
        joint_names: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let section = RobotSection {
            model: Some("kinematic".into()),
            joints: dof,
            joint_names: joint_names.clone(),
            ..RobotSection::default()
        };
        let model =
            ctopp_cli::problem_file::build_kinematic(&section).map_err(|e| anyhow_to_py(py, &e))?;
        Ok(PyRobot {
            spec: RobotSpec::Kinematic {
                joints: dof,
                joint_names,
                model: Arc::new(model),
            },
        })
    }

    /// A serial arm read from a URDF file: the chain from `base_link` to `tip_link` (defaults:
    /// the tree's root and its only leaf), inverse dynamics by recursive Newton–Euler.
    ///
    /// `gravity` is a vector in the base frame (default (0, 0, -9.81)); viscous damping in the
    /// file is refused unless `ignore_damping=True`; `viscous` gives per-joint viscous friction
    /// coefficients τᵢ += viscousᵢ q̇ᵢ (the problem file's `robot.viscous`). Effort and velocity
    /// limits of the URDF are the defaults of a Problem's `torque` and `velocity`. Files over
    /// the library's 16 MiB URDF cap are refused unread.
    #[staticmethod]
    #[pyo3(signature = (file, *, base_link=None, tip_link=None, gravity=None, ignore_damping=false, viscous=None))]
    fn urdf(
        py: Python<'_>,
        file: std::path::PathBuf,
        base_link: Option<String>,
        tip_link: Option<String>,
        gravity: Option<Bound<'_, PyAny>>,
        ignore_damping: bool,
        viscous: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let text = ctopp::input::read_text(&file, ctopp::input::MAX_URDF_BYTES).map_err(|e| {
            crate::errors::io_error(
                &file,
                &e,
                format!("cannot read the URDF file {}: {e}", file.display()),
            )
        })?;
        let options = UrdfOptions {
            base_link,
            tip_link,
            gravity: match &gravity {
                Some(g) => fixed::<3>(g, "robot.gravity")?,
                None => UrdfOptions::default().gravity,
            },
            ignore_damping,
        };
        let viscous = optional_vector(viscous.as_ref(), "robot.viscous")?;
        Self::from_urdf_text(py, text, file.display().to_string(), options, viscous)
    }

    /// A robot whose inverse dynamics is `fn(q, qd, qdd) -> tau` (numpy float64 arrays of
    /// length `dof` in, any array-like of `dof` numbers out): e.g. Pinocchio's `rnea`.
    ///
    /// The solver calls `fn` three times per grid point and once per checked sample, from
    /// whatever thread runs the solve, holding the GIL only for the call. If `fn` raises (or
    /// returns the wrong shape or a non-finite value), the solve stops using it and
    /// `Problem.solve()` raises that exception. `joint_names`, `effort` and `velocity` are
    /// optional model data (names for summaries; default limits for a Problem).
    #[staticmethod]
    #[pyo3(signature = (function, dof, *, joint_names=None, effort=None, velocity=None, prismatic=None))]
    fn from_inverse_dynamics(
        function: Bound<'_, PyAny>,
        dof: usize,
        joint_names: Option<Vec<String>>,
        effort: Option<Bound<'_, PyAny>>,
        velocity: Option<Bound<'_, PyAny>>,
        prismatic: Option<Vec<bool>>,
    ) -> PyResult<Self> {
        if !function.is_callable() {
            return Err(invalid(
                "robot.function",
                "must be callable as fn(q, qd, qdd) -> tau",
            ));
        }
        if dof == 0 || dof > MAX_CALLBACK_DOF {
            return Err(invalid(
                "robot.dof",
                format!("must be a number of joints from 1 to {MAX_CALLBACK_DOF}, got {dof}"),
            ));
        }
        let names = joint_names.unwrap_or_else(|| (1..=dof).map(|i| format!("joint{i}")).collect());
        let effort = optional_vector(effort.as_ref(), "robot.effort")?;
        let velocity = optional_vector(velocity.as_ref(), "robot.velocity")?;
        let prismatic = prismatic.unwrap_or_else(|| vec![false; dof]);
        for (field, len) in [
            ("robot.joint_names", Some(names.len())),
            ("robot.effort", effort.as_ref().map(Vec::len)),
            ("robot.velocity", velocity.as_ref().map(Vec::len)),
            ("robot.prismatic", Some(prismatic.len())),
        ] {
            if let Some(len) = len.filter(|&l| l != dof) {
                return Err(invalid(
                    field,
                    format!("has {len} values but the robot has {dof} joints"),
                ));
            }
        }
        let joints = (0..dof)
            .map(|i| JointInfo {
                name: names[i].clone(),
                kind: if prismatic[i] {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                position: None,
                effort: effort.as_ref().map(|e| e[i]),
                velocity: velocity.as_ref().map(|v| v[i]),
            })
            .collect();
        Ok(PyRobot {
            spec: RobotSpec::Callback {
                function: function.unbind(),
                joints,
            },
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.joints().len()
    }

    /// Joint names, in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joints().into_iter().map(|j| j.name).collect()
    }

    /// "scara", "urdf", "kinematic" or "callback".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.spec {
            RobotSpec::Scara { .. } => "scara",
            RobotSpec::Urdf { .. } => "urdf",
            RobotSpec::Kinematic { .. } => "kinematic",
            RobotSpec::Callback { .. } => "callback",
        }
    }

    /// The model's effort limits per joint (None where the model has none).
    #[getter]
    fn effort(&self) -> Vec<Option<f64>> {
        self.joints().into_iter().map(|j| j.effort).collect()
    }

    /// The model's velocity limits per joint (None where the model has none).
    #[getter]
    fn velocity(&self) -> Vec<Option<f64>> {
        self.joints().into_iter().map(|j| j.velocity).collect()
    }

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) (+ Coulomb friction) as a numpy array.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        qd: Bound<'py, PyAny>,
        qdd: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (model, callback) = self.model(py);
        let n = model.dof();
        let q = vector(&q, "q")?;
        let qd = vector(&qd, "qd")?;
        let qdd = vector(&qdd, "qdd")?;
        for (field, v) in [("q", &q), ("qd", &qd), ("qdd", &qdd)] {
            ctopp::error::check_len(field, v, n).map_err(|e| to_py(py, &e))?;
        }
        let mut tau = vec![0.0; n];
        model.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        if let Some(err) = callback.and_then(|c| c.take_error()) {
            return Err(err);
        }
        Ok(array1(py, &tau))
    }

    fn __repr__(&self) -> String {
        match &self.spec {
            RobotSpec::Scara { .. } => "Robot.scara(...)".into(),
            RobotSpec::Urdf { file, model, .. } => format!(
                "Robot.urdf({file:?}, base_link={:?}, tip_link={:?})",
                model.base_link(),
                model.tip_link()
            ),
            RobotSpec::Kinematic { model, .. } => {
                format!("Robot.kinematic(dof={})", model.dof())
            }
            RobotSpec::Callback { joints, .. } => {
                format!(
                    "Robot.from_inverse_dynamics(<function>, dof={})",
                    joints.len()
                )
            }
        }
    }

    /// Pickles as the construction arguments (the URDF text itself for URDF robots).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        match &self.spec {
            RobotSpec::Scara { params, .. } => {
                state.set_item("kind", "scara")?;
                state.set_item("lengths", params.lengths.to_vec())?;
                state.set_item("l0", params.l0)?;
                state.set_item("masses", params.masses.to_vec())?;
                state.set_item("inertias", params.inertias.to_vec())?;
                state.set_item("gravity", params.gravity)?;
                state.set_item("elbow", params.elbow)?;
                state.set_item("stroke", vec![params.stroke.0, params.stroke.1])?;
                state.set_item("viscous", params.viscous.to_vec())?;
                state.set_item("effort", params.effort.to_vec())?;
            }
            RobotSpec::Urdf {
                text,
                file,
                options,
                viscous,
                ..
            } => {
                state.set_item("kind", "urdf")?;
                state.set_item("viscous", viscous.clone())?;
                state.set_item("text", text)?;
                state.set_item("file", file)?;
                state.set_item("base_link", options.base_link.clone())?;
                state.set_item("tip_link", options.tip_link.clone())?;
                state.set_item("gravity", options.gravity.to_vec())?;
                state.set_item("ignore_damping", options.ignore_damping)?;
            }
            RobotSpec::Kinematic {
                joints,
                joint_names,
                ..
            } => {
                state.set_item("kind", "kinematic")?;
                state.set_item("dof", *joints)?;
                state.set_item("joint_names", joint_names.clone())?;
            }
            RobotSpec::Callback { function, joints } => {
                let pickle = py.import("pickle")?;
                if let Err(e) = pickle.call_method1("dumps", (function.bind(py),)) {
                    let err = pyo3::exceptions::PyTypeError::new_err(format!(
                        "this Robot calls a Python function that cannot be pickled ({}); to ship it to other processes, define the function at module level (or pass a picklable callable object)",
                        e.value(py)
                    ));
                    err.set_cause(py, Some(e));
                    return Err(err);
                }
                state.set_item("kind", "callback")?;
                state.set_item("function", function.bind(py))?;
                state.set_item("dof", joints.len())?;
                state.set_item(
                    "joint_names",
                    joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
                )?;
                state.set_item(
                    "effort",
                    joints.iter().map(|j| j.effort).collect::<Option<Vec<_>>>(),
                )?;
                state.set_item(
                    "velocity",
                    joints
                        .iter()
                        .map(|j| j.velocity)
                        .collect::<Option<Vec<_>>>(),
                )?;
                state.set_item(
                    "prismatic",
                    joints
                        .iter()
                        .map(|j| j.kind == JointKind::Prismatic)
                        .collect::<Vec<_>>(),
                )?;
            }
        }
        let restore = py.import("ctopp")?.getattr("_restore_robot")?;
        PyTuple::new(py, [restore, PyTuple::new(py, [state])?.into_any()])
    }
}

impl PyRobot {
    pub(crate) fn from_scara_params(p: ScaraParams) -> PyResult<Self> {
        let model = Python::attach(|py| Scara::new(p.clone()).map_err(|e| to_py(py, &e)))?;
        Ok(PyRobot {
            spec: RobotSpec::Scara {
                params: p,
                model: Arc::new(model),
            },
        })
    }

    pub(crate) fn from_urdf_text(
        py: Python<'_>,
        text: String,
        file: String,
        options: UrdfOptions,
        viscous: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        // the file it came from: the report looks its meshes up from there
        let mut model = UrdfRobot::from_urdf_str(&text, &options)
            .map_err(|e| to_py(py, &e))?
            .with_source_file(&file);
        if let Some(v) = &viscous {
            model = model.with_viscous_friction(v).map_err(|e| to_py(py, &e))?;
        }
        Ok(PyRobot {
            spec: RobotSpec::Urdf {
                text,
                file,
                options,
                viscous,
                model: Arc::new(model),
            },
        })
    }
}

/// Restores a URDF robot from its pickled text (see `ctopp._restore_robot`).
#[pyfunction]
#[pyo3(signature = (text, file, base_link, tip_link, gravity, ignore_damping, viscous=None))]
#[allow(clippy::too_many_arguments)]
pub fn _urdf_from_text(
    py: Python<'_>,
    text: String,
    file: String,
    base_link: Option<String>,
    tip_link: Option<String>,
    gravity: Bound<'_, PyAny>,
    ignore_damping: bool,
    viscous: Option<Vec<f64>>,
) -> PyResult<PyRobot> {
    let options = UrdfOptions {
        base_link,
        tip_link,
        gravity: fixed::<3>(&gravity, "robot.gravity")?,
        ignore_damping,
    };
    PyRobot::from_urdf_text(py, text, file, options, viscous)
}

/// A [`Robot`] whose inverse dynamics calls a Python function.
///
/// The trait's `inverse_dynamics` cannot fail, so the first error (an exception in the function,
/// a wrong shape, a non-finite torque) is kept here; from then on the function is not called
/// again and the torques are zero, and the caller raises the kept error once the solve returns.
pub struct CallbackRobot {
    function: Py<PyAny>,
    joints: Vec<JointInfo>,
    error: Mutex<Option<PyErr>>,
}

impl CallbackRobot {
    /// The first error the function raised, if any (taking it out).
    pub fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut slot| slot.take())
    }

    /// Stops calling the function (Ctrl-C): until the solve stops at its cancel token it
    /// runs on zero torques, and its outcome is discarded.
    pub fn cancel(&self) {
        self.record(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "the solve was interrupted",
        ));
    }

    fn failed(&self) -> bool {
        self.error.lock().map(|slot| slot.is_some()).unwrap_or(true)
    }

    fn record(&self, err: PyErr) {
        if let Ok(mut slot) = self.error.lock() {
            slot.get_or_insert(err);
        }
    }

    fn call(
        &self,
        py: Python<'_>,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> PyResult<()> {
        let args = (array1(py, q), array1(py, qd), array1(py, qdd));
        let out = self.function.bind(py).call1(args).inspect_err(|e| {
            let note = format!(
                "raised by the inverse-dynamics function of a ctopp.Robot at q = {q:?}, qd = {qd:?}, qdd = {qdd:?}"
            );
            crate::errors::add_note(py, e, note);
        })?;
        let values: PyArrayLike1<'_, f64, AllowTypeChange> = out.extract().map_err(|e| {
            invalid(
                "robot.function",
                format!(
                    "must return an array of {} torques, got {} ({e})",
                    tau.len(),
                    type_name(&out)
                ),
            )
        })?;
        let values = values.as_array();
        if values.len() != tau.len() {
            return Err(invalid(
                "robot.function",
                format!(
                    "returned {} values for a robot with {} joints",
                    values.len(),
                    tau.len()
                ),
            ));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                "robot.function",
                format!(
                    "returned a non-finite torque {} for joint {} at q = {q:?}",
                    values[i],
                    i + 1
                ),
            ));
        }
        for (t, v) in tau.iter_mut().zip(values.iter()) {
            *t = *v;
        }
        Ok(())
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".into())
}

impl Robot for CallbackRobot {
    fn dof(&self) -> usize {
        self.joints.len()
    }

    fn joints(&self) -> Vec<JointInfo> {
        self.joints.clone()
    }

    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        if !self.failed() {
            match Python::attach(|py| self.call(py, q, qd, qdd, tau)) {
                Ok(()) => return,
                Err(e) => self.record(e),
            }
        }
        tau.fill(0.0);
    }
}
