//! `ctopp.Solution` (a solved problem) and `ctopp.Trajectory` (its samples in time).

use std::path::PathBuf;
use std::sync::Arc;

use ctopp::{Profile, Trajectory};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{array1, array2, float_array1, float_array2, vector};
use crate::errors::{anyhow_to_py, invalid, to_py};
use crate::options::check_rate;
use crate::solve::{self, Prepared, Preparer, Solved};

/// The solution of a Problem: the optimal profile ṡ(s) on the grid, its duration and objective,
/// how it was obtained, and the CLI's summary.
///
/// - duration (s), objective (formulation §2's objective; the duration for time-only problems)
/// - status: "optimal" or "near-optimal" (feasible and within the certified gap), the CLI's words;
///   solver: the CLI's name of the solver that ran ("reachability", "interior-point (path
///   form)", "interior-point (conic)", "Clarabel"); iterations
/// - s, sd (ṡ), t (time) at the grid points, b = ṡ²; sdd: s̈ on each interval (one fewer)
/// - summary: the dict the CLI writes as summary.json (certificate, sampled limit ratios,
///   guarantee report, limits and their sources, warnings)
/// - sample(rate_hz) → Trajectory; write(folder) → the CLI's files and plots
///
/// Solutions pickle (the problem, the profile and the summary).
#[pyclass(module = "ctopp", name = "Solution", frozen)]
pub struct PySolution {
    /// The `Problem` object (for `.problem` and pickling).
    problem: Py<PyAny>,
    /// Prepares that problem again: to sample at another rate, or to re-solve when unpickled.
    source: Preparer,
    data: Arc<SolutionData>,
}

/// The numbers of a solution, and the library objects while they are at hand (not after
/// unpickling).
struct SolutionData {
    duration: f64,
    objective: f64,
    status: String,
    solver: String,
    iterations: u32,
    profile: Profile,
    summary: String,
    live: Option<Live>,
}

struct Live {
    prepared: Prepared,
    solved: Solved,
}

impl SolutionData {
    fn live(prepared: Prepared, solved: Solved) -> Self {
        let report = solved.solution.report();
        let terms = solved.solution.terms();
        SolutionData {
            duration: terms.duration,
            objective: terms.total,
            status: status_token(&report.status),
            solver: report.solver.to_string(),
            iterations: report.iterations,
            profile: solved.solution.profile().clone(),
            summary: solved.summary_json.clone(),
            live: Some(Live { prepared, solved }),
        }
    }
}

/// The `Solution` of a run of `problem`, or the exception it raised.
pub(crate) fn finish(
    py: Python<'_>,
    problem: &Bound<'_, PyAny>,
    source: Preparer,
    prepared: Prepared,
    outcome: ctopp::Result<Solved>,
) -> PyResult<PySolution> {
    let data = finish_data(py, prepared, outcome)?;
    Ok(PySolution {
        problem: problem.clone().unbind(),
        source,
        data: Arc::new(data),
    })
}

/// The numbers of a run, or the exception it raised (a callback robot's error first).
fn finish_data(
    py: Python<'_>,
    prepared: Prepared,
    outcome: ctopp::Result<Solved>,
) -> PyResult<SolutionData> {
    if let Some(err) = solve::callback_error(&prepared) {
        return Err(err);
    }
    match outcome {
        Ok(solved) => Ok(SolutionData::live(prepared, solved)),
        Err(e) => Err(inertia_free_callback(&prepared, &e).unwrap_or_else(|| to_py(py, &e))),
    }
}

/// A callback robot whose torques do not change with `qdd` (no inertia: a constant or
/// `qdd`-blind function) gives no limit on the speed, which the library reports as a path
/// without derivatives; the function is to blame, and the error says so.
fn inertia_free_callback(prepared: &Prepared, e: &ctopp::Error) -> Option<PyErr> {
    let ctopp::Error::InvalidInput { field, .. } = e else {
        return None;
    };
    prepared.callback.as_ref().filter(|_| field == "path")?;
    let (robot, path) = (&prepared.problem.robot, &prepared.problem.path);
    let n = robot.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(0.5, &mut q, &mut dq, &mut ddq).ok()?;
    let zero = vec![0.0; n];
    let mut at_rest = vec![0.0; n];
    robot.inverse_dynamics(&q, &zero, &zero, &mut at_rest);
    let mut pushed = vec![0.0; n];
    for i in 0..n {
        let mut qdd = zero.clone();
        qdd[i] = 1.0;
        robot.inverse_dynamics(&q, &zero, &qdd, &mut pushed);
        if pushed != at_rest {
            return None;
        }
    }
    Some(invalid(
        "robot.function",
        format!(
            "its torques do not change with qdd (at the path's middle, q = {q:?}: {at_rest:?} for qdd = 0 and for each unit qdd): a robot has inertia, τ = M(q) qdd + …, so no torque limit bounds the speed. Check the function's arguments (q, qd, qdd) and that it uses qdd"
        ),
    ))
}

/// The status as the CLI's word: "optimal" or "near-optimal" (the CLI prints the library's
/// `Display`, whose word is what comes before its parenthesised explanation).
fn status_token(status: &ctopp::SolveStatus) -> String {
    match status {
        ctopp::SolveStatus::Optimal => "optimal".into(),
        ctopp::SolveStatus::AlmostOptimal => "near-optimal".into(),
        // A status added to the library later: its displayed word.
        other => other
            .to_string()
            .split(" (")
            .next()
            .unwrap_or_default()
            .into(),
    }
}

#[pymethods]
impl PySolution {
    /// Duration of the trajectory (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.data.duration
    }

    /// Value of the objective at the solution (equal to the duration for time-only problems).
    #[getter]
    fn objective(&self) -> f64 {
        self.data.objective
    }

    /// "optimal" or "near-optimal" (feasible and within the certified gap), as the CLI says.
    #[getter]
    fn status(&self) -> &str {
        &self.data.status
    }

    /// The solver that produced the profile, as the CLI names it: "reachability",
    /// "interior-point (path form)", "interior-point (conic)" or "Clarabel".
    #[getter]
    fn solver(&self) -> &str {
        &self.data.solver
    }

    /// Solver iterations (interior-point iterations for the SOCP).
    #[getter]
    fn iterations(&self) -> u32 {
        self.data.iterations
    }

    /// The problem this solves.
    #[getter]
    fn problem(&self, py: Python<'_>) -> Py<PyAny> {
        self.problem.clone_ref(py)
    }

    /// Grid points s_k (N + 1).
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.data.profile.s())
    }

    /// Path speed ṡ at the grid points (N + 1).
    #[getter]
    fn sd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.data.profile.speeds())
    }

    /// Path acceleration s̈ on each interval [s_k, s_k+1] (N values).
    #[getter]
    fn sdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.data.profile.a())
    }

    /// b = ṡ² at the grid points (N + 1), the solver's variable.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.data.profile.b())
    }

    /// Time at the grid points (N + 1), from t = 0.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let times = self.data.profile.times().map_err(|e| to_py(py, &e))?;
        Ok(array1(py, &times))
    }

    /// The CLI's summary.json as a dict (a new dict at each access).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .getattr("loads")?
            .call1((self.data.summary.as_str(),))
    }

    /// The trajectory sampled at `rate_hz` (uniform times j/rate_hz plus the exact end point),
    /// with exact joint states and the model's torques at every sample.
    #[pyo3(signature = (rate_hz=1000.0))]
    fn sample(&self, py: Python<'_>, rate_hz: f64) -> PyResult<PyTrajectory> {
        let rate_hz = check_rate(rate_hz)?;
        if let Some(live) = &self.data.live {
            if live.prepared.options.rate_hz == rate_hz {
                return PyTrajectory::new(py, &live.solved.trajectory);
            }
        }
        let prepared = (self.source)(py);
        let profile = &self.data.profile;
        let sampled = py.detach(|| {
            Trajectory::sample(
                prepared.problem.robot.as_ref(),
                prepared.problem.path.as_ref(),
                profile,
                rate_hz,
            )
        });
        if let Some(err) = solve::callback_error(&prepared) {
            return Err(err);
        }
        PyTrajectory::new(py, &sampled.map_err(|e| to_py(py, &e))?)
    }

    /// Writes the CLI's output files into `folder`: trajectory.csv, profile.csv, summary.json
    /// and the plots (unless plots=False; default: the problem's setting). Files go into a
    /// staging folder first: a failed write leaves nothing behind. Returns the file names.
    #[pyo3(signature = (folder, plots=None))]
    fn write(&self, py: Python<'_>, folder: PathBuf, plots: Option<bool>) -> PyResult<Vec<String>> {
        if folder.as_os_str().is_empty() {
            return Err(invalid(
                "folder",
                "is empty: give the folder to write into (\".\" for the current folder)",
            ));
        }
        let resolved;
        let live = match &self.data.live {
            Some(live) => live,
            None => {
                // Unpickled: the library objects are re-derived by solving again (solves are
                // deterministic), and checked against the stored duration.
                let prepared = (self.source)(py);
                let outcome = py.detach(|| solve::run(&prepared));
                resolved = finish_data(py, prepared, outcome)?;
                if (resolved.duration - self.data.duration).abs() > 1e-12 * self.data.duration {
                    return Err(invalid(
                        "solution",
                        format!(
                            "re-solving the unpickled problem gave {} s instead of {} s (another ctopp version?)",
                            resolved.duration, self.data.duration
                        ),
                    ));
                }
                resolved
                    .live
                    .as_ref()
                    .ok_or_else(|| invalid("solution", "no solution"))?
            }
        };
        let plots = plots.unwrap_or(live.prepared.options.plots);
        let written = py.detach(|| write_files(&folder, live, plots));
        if let Some(err) = solve::callback_error(&live.prepared) {
            return Err(err);
        }
        written.map_err(|e| anyhow_to_py(py, &e))
    }

    fn __repr__(&self) -> String {
        format!(
            "Solution(duration={:.6}, status={:?}, solver={:?}, grid_points={})",
            self.data.duration,
            self.data.status,
            self.data.solver,
            self.data.profile.s().len()
        )
    }

    /// Pickles as the problem, the profile and the summary.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = PyDict::new(py);
        state.set_item("duration", self.data.duration)?;
        state.set_item("objective", self.data.objective)?;
        state.set_item("status", &self.data.status)?;
        state.set_item("solver", &self.data.solver)?;
        state.set_item("iterations", self.data.iterations)?;
        state.set_item("s", array1(py, self.data.profile.s()))?;
        state.set_item("b", array1(py, self.data.profile.b()))?;
        state.set_item("summary", &self.data.summary)?;
        let restore = py.import("ctopp._ctopp")?.getattr("_restore_solution")?;
        let args = PyTuple::new(
            py,
            [self.problem.bind(py).clone().into_any(), state.into_any()],
        )?;
        PyTuple::new(py, [restore, args.into_any()])
    }
}

impl PySolution {
    /// Rebuilds a pickled solution of `problem` from its state (see `__reduce__`).
    pub(crate) fn restored(
        problem: &Bound<'_, PyAny>,
        source: Preparer,
        state: &Bound<'_, PyDict>,
    ) -> PyResult<Self> {
        let item = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            state
                .get_item(key)?
                .ok_or_else(|| invalid("solution state", format!("misses `{key}`")))
        };
        // Library profiles are made from b (a follows), so this gives the same profile.
        let profile = Profile::from_b(vector(&item("s")?, "s")?, vector(&item("b")?, "b")?)
            .map_err(|e| to_py(state.py(), &e))?;
        let data = SolutionData {
            duration: item("duration")?.extract()?,
            objective: item("objective")?.extract()?,
            status: item("status")?.extract()?,
            solver: item("solver")?.extract()?,
            iterations: item("iterations")?.extract()?,
            profile,
            summary: item("summary")?.extract()?,
            live: None,
        };
        Ok(PySolution {
            problem: problem.clone().unbind(),
            source,
            data: Arc::new(data),
        })
    }
}

/// The CLI's files for a live solution.
fn write_files(folder: &std::path::Path, live: &Live, plots: bool) -> anyhow::Result<Vec<String>> {
    use ctopp_cli::output;
    output::folder::check_writable(folder)?;
    output::folder::check_inputs_safe(folder, &live.prepared.options.inputs)?;
    let s = &live.solved;
    output::write_all(
        folder,
        &output::Outputs {
            problem: &s.problem,
            solution: &s.solution,
            trajectory: &s.trajectory,
            summary: &s.summary,
            plots,
            simulations: &[],
            inputs: &live.prepared.options.inputs,
        },
    )
    .map(|written| written.names)
}

/// A trajectory sampled in time: t, s, sd, sdd of shape (n,) and q, qd, qdd, tau, qddd (joint
/// jerk) and tau_rate (torque rate, NaN without dynamics) of shape (n, dof), float64 numpy
/// arrays (the same array objects at each access).
#[pyclass(module = "ctopp", name = "Trajectory", frozen)]
pub struct PyTrajectory {
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    #[pyo3(get)]
    s: Py<PyArray1<f64>>,
    #[pyo3(get)]
    sd: Py<PyArray1<f64>>,
    #[pyo3(get)]
    sdd: Py<PyArray1<f64>>,
    #[pyo3(get)]
    q: Py<PyArray2<f64>>,
    #[pyo3(get)]
    qd: Py<PyArray2<f64>>,
    #[pyo3(get)]
    qdd: Py<PyArray2<f64>>,
    #[pyo3(get)]
    tau: Py<PyArray2<f64>>,
    #[pyo3(get)]
    qddd: Py<PyArray2<f64>>,
    #[pyo3(get)]
    tau_rate: Py<PyArray2<f64>>,
    /// Number of joints.
    #[pyo3(get)]
    dof: usize,
}

impl PyTrajectory {
    fn new(py: Python<'_>, tr: &Trajectory) -> PyResult<Self> {
        let n = tr.dof;
        Ok(PyTrajectory {
            t: array1(py, &tr.t).unbind(),
            s: array1(py, &tr.s).unbind(),
            sd: array1(py, &tr.sd).unbind(),
            sdd: array1(py, &tr.sdd).unbind(),
            q: array2(py, tr.q.as_slice(), n)?.unbind(),
            qd: array2(py, tr.qd.as_slice(), n)?.unbind(),
            qdd: array2(py, tr.qdd.as_slice(), n)?.unbind(),
            tau: array2(py, tr.tau.as_slice(), n)?.unbind(),
            qddd: array2(py, tr.qddd.as_slice(), n)?.unbind(),
            tau_rate: array2(py, tr.tau_rate.as_slice(), n)?.unbind(),
            dof: n,
        })
    }
}

#[pymethods]
impl PyTrajectory {
    /// Rebuilds a trajectory from its arrays (used by pickle).
    #[new]
    #[pyo3(signature = (t, s, sd, sdd, q, qd, qdd, tau, qddd=None, tau_rate=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        t: Bound<'_, PyAny>,
        s: Bound<'_, PyAny>,
        sd: Bound<'_, PyAny>,
        sdd: Bound<'_, PyAny>,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
        qdd: Bound<'_, PyAny>,
        tau: Bound<'_, PyAny>,
        qddd: Option<Bound<'_, PyAny>>,
        tau_rate: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        // Any numeric dtype (float32, int, lists) is converted to float64, naming the argument.
        let [t, s, sd, sdd] = [(t, "t"), (s, "s"), (sd, "sd"), (sdd, "sdd")]
            .map(|(a, name)| float_array1(&a, &format!("Trajectory.{name}")));
        let [q, qd, qdd, tau] = [(q, "q"), (qd, "qd"), (qdd, "qdd"), (tau, "tau")]
            .map(|(a, name)| float_array2(&a, &format!("Trajectory.{name}")));
        let (t, s, sd, sdd) = (t?, s?, sd?, sdd?);
        let (q, qd, qdd, tau) = (q?, qd?, qdd?, tau?);
        use numpy::PyUntypedArrayMethods;
        let n = t.len();
        let dof = q.shape().get(1).copied().unwrap_or(0);
        let nan = || array2(py, &vec![f64::NAN; n * dof], dof.max(1));
        let [qddd, tau_rate] = [(qddd, "qddd"), (tau_rate, "tau_rate")].map(|(a, name)| match a {
            Some(a) => float_array2(&a, &format!("Trajectory.{name}")),
            None => nan(),
        });
        let (qddd, tau_rate) = (qddd?, tau_rate?);
        let ok = [&s, &sd, &sdd].iter().all(|a| a.len() == n)
            && [&q, &qd, &qdd, &tau, &qddd, &tau_rate]
                .iter()
                .all(|a| a.shape() == [n, dof]);
        if !ok {
            return Err(invalid(
                "trajectory",
                "t, s, sd, sdd must have n values and q, qd, qdd, tau shape (n, dof)",
            ));
        }
        Ok(PyTrajectory {
            t: t.unbind(),
            s: s.unbind(),
            sd: sd.unbind(),
            sdd: sdd.unbind(),
            q: q.unbind(),
            qd: qd.unbind(),
            qdd: qdd.unbind(),
            tau: tau.unbind(),
            qddd: qddd.unbind(),
            tau_rate: tau_rate.unbind(),
            dof,
        })
    }

    /// Duration: the last sample time.
    #[getter]
    fn duration(&self, py: Python<'_>) -> PyResult<f64> {
        use numpy::PyUntypedArrayMethods;
        let t = self.t.bind(py);
        let n = t.len();
        if n == 0 {
            return Ok(0.0);
        }
        t.get_item(n - 1)?.extract()
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        use numpy::PyUntypedArrayMethods;
        self.t.bind(py).len()
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Trajectory(<{} samples × {} joints>)",
            self.__len__(py),
            self.dof
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let class = py.get_type::<PyTrajectory>().into_any();
        let args = PyTuple::new(
            py,
            [
                self.t.bind(py).clone().into_any(),
                self.s.bind(py).clone().into_any(),
                self.sd.bind(py).clone().into_any(),
                self.sdd.bind(py).clone().into_any(),
                self.q.bind(py).clone().into_any(),
                self.qd.bind(py).clone().into_any(),
                self.qdd.bind(py).clone().into_any(),
                self.tau.bind(py).clone().into_any(),
                self.qddd.bind(py).clone().into_any(),
                self.tau_rate.bind(py).clone().into_any(),
            ],
        )?;
        PyTuple::new(py, [class, args.into_any()])
    }
}
