//! Solving without the GIL: [`run`] is pure library work (safe on any thread) on a
//! [`Prepared`] problem.

use std::sync::{mpsc, Arc};
use std::time::Duration;

use ctopp::{Cancel, Problem, Solution, SolverSettings, Trajectory};
use pyo3::prelude::*;

use crate::options::RunOptions;
use crate::robot::CallbackRobot;

/// A problem ready to solve: the library problem (with its own callback robot, if any).
pub(crate) struct Prepared {
    pub problem: Problem,
    pub callback: Option<Arc<CallbackRobot>>,
    pub options: Arc<RunOptions>,
}

/// Makes a problem's [`Prepared`] afresh (with a fresh callback robot): how a solution reaches
/// its problem again without knowing the problem class.
pub(crate) type Preparer = Arc<dyn Fn(Python<'_>) -> Prepared + Send + Sync>;

/// What a solve produced: the solution, its trajectory at the problem's rate and the summary.
pub(crate) struct Solved {
    pub problem: Problem,
    pub solution: Solution,
    pub trajectory: Trajectory,
    /// `summary.json` of the CLI, and the same as JSON text.
    pub summary: ctopp_cli::output::summary::Summary,
    pub summary_json: String,
}

/// Solves as the CLI does: guaranteed limits unless the problem asks for the plain solution,
/// then the trajectory at the problem's rate and the summary.
pub(crate) fn run(p: &Prepared) -> ctopp::Result<Solved> {
    run_with(p, &Cancel::new())
}

/// [`run`], stopped with `Error::Cancelled` once `cancel` is set.
pub(crate) fn run_with(p: &Prepared, cancel: &Cancel) -> ctopp::Result<Solved> {
    let options = ctopp::SolveOptions {
        solver: SolverSettings {
            solver: p.options.solver,
            ..SolverSettings::default()
        },
        guarantee: p.options.guarantee.clone(),
        rate_hz: p.options.rate_hz,
        cancel: cancel.clone(),
    };
    let ctopp::pipeline::Run {
        solution,
        trajectory,
    } = ctopp::pipeline::run(&p.problem, &options)?;
    let summary = build_summary(p, &solution, &trajectory);
    // The summary holds numbers, strings and vectors only: serialising it cannot fail (and a
    // failure would still leave the solution usable).
    let summary_json =
        serde_json::to_string(&summary).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    Ok(Solved {
        problem: p.problem.clone(),
        solution,
        trajectory,
        summary,
        summary_json,
    })
}

/// The CLI's `summary.json` for a solve.
fn build_summary(
    p: &Prepared,
    solution: &Solution,
    trajectory: &Trajectory,
) -> ctopp_cli::output::summary::Summary {
    let mut summary = ctopp_cli::output::summary::Summary::new(
        &p.problem,
        solution,
        trajectory,
        p.options.rate_hz,
        &p.options.limit_sources,
    );
    summary.guarantee = solution
        .guarantee()
        .map(ctopp_cli::output::summary::GuaranteeSummary::from);
    summary.warnings = p.options.warnings.clone();
    summary
}

/// The error a callback robot's function raised during the solve, if any; it wins over the
/// library's outcome (which was computed from the zeros returned after the failure).
pub(crate) fn callback_error(prepared: &Prepared) -> Option<PyErr> {
    prepared.callback.as_ref().and_then(|c| c.take_error())
}

/// How often a waiting thread lets Python run its signal handlers (Ctrl-C).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Stack of the thread a solve runs on (the main thread's usual size).
const SOLVE_STACK_BYTES: usize = 8 << 20;

/// How long an interrupted wait joins the solve thread: the library stops at its next check
/// (between iterations); a single long step that cannot be cut (Clarabel's) is left to finish
/// in the background after this.
const JOIN_WAIT: Duration = Duration::from_secs(10);

/// Runs `work` on a thread of its own while this one waits with the GIL released, waking every
/// [`SIGNAL_POLL`] to run Python's signal handlers. Ctrl-C sets `cancel` (the library returns
/// `Cancelled` at its next check, a batch starts no further problem) and stops `callbacks`
/// calling Python, then joins the thread (up to [`JOIN_WAIT`]) and raises `KeyboardInterrupt`:
/// no solve goes on in the background.
pub(crate) fn interruptible<T, F>(
    py: Python<'_>,
    cancel: &Cancel,
    callbacks: &[Arc<CallbackRobot>],
    work: F,
) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::Builder::new()
        .name("ctopp-solve".into())
        .stack_size(SOLVE_STACK_BYTES)
        .spawn(move || {
            // The receiver is gone only after an interrupt: the outcome is not wanted then.
            let _ = tx.send(work());
        })
        .map_err(|e| crate::errors::invalid("solve", format!("cannot start a thread: {e}")))?;
    // (In a mutex: the closure given to `detach` must be `Sync`, a receiver is not.)
    let rx = std::sync::Mutex::new(rx);
    let wait = |timeout| {
        py.detach(|| match rx.lock() {
            Ok(rx) => rx.recv_timeout(timeout),
            Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
        })
    };
    loop {
        match wait(SIGNAL_POLL) {
            Ok(value) => {
                let _ = worker.join(); // it has sent its outcome: it ends now
                return Ok(value);
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.cancel();
                    callbacks.iter().for_each(|c| c.cancel());
                    if !matches!(wait(JOIN_WAIT), Err(mpsc::RecvTimeoutError::Timeout)) {
                        let _ = py.detach(|| worker.join());
                    }
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(crate::errors::invalid(
                    "solve",
                    "the solve stopped unexpectedly (a panic in ctopp: please report it)",
                ))
            }
        }
    }
}

/// [`run`] on its own thread, interruptible by Ctrl-C (see [`interruptible`]); gives the
/// prepared problem back with the outcome.
pub(crate) fn run_interruptible(
    py: Python<'_>,
    prepared: Prepared,
) -> PyResult<(Prepared, ctopp::Result<Solved>)> {
    let cancel = Cancel::new();
    let callbacks: Vec<_> = prepared.callback.iter().cloned().collect();
    let token = cancel.clone();
    interruptible(py, &cancel, &callbacks, move || {
        let outcome = run_with(&prepared, &token);
        (prepared, outcome)
    })
}
