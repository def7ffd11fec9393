//! Solving without the GIL: [`run`] is pure library work (safe on any thread) on a
//! [`Prepared`] problem.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use ctopp::{Problem, Solution, SolverSettings, Trajectory};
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
    let options = ctopp::SolveOptions {
        solver: SolverSettings {
            solver: p.options.solver,
            ..SolverSettings::default()
        },
        guarantee: p.options.guarantee.clone(),
        rate_hz: p.options.rate_hz,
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

/// Runs `work` on a thread of its own while this one waits with the GIL released, waking every
/// [`SIGNAL_POLL`] to run Python's signal handlers: Ctrl-C raises `KeyboardInterrupt` at once,
/// after setting `cancel` (a batch then starts no further problem, a callback robot stops
/// calling Python). The library has no cancellation hook, so a solve under way finishes in
/// the background and its outcome is dropped.
pub(crate) fn interruptible<T, F>(py: Python<'_>, cancel: &Arc<AtomicBool>, work: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("ctopp-solve".into())
        .stack_size(SOLVE_STACK_BYTES)
        .spawn(move || {
            // The receiver is gone only after an interrupt: the outcome is not wanted then.
            let _ = tx.send(work());
        })
        .map_err(|e| crate::errors::invalid("solve", format!("cannot start a thread: {e}")))?;
    // (In a mutex: the closure given to `detach` must be `Sync`, a receiver is not.)
    let rx = std::sync::Mutex::new(rx);
    loop {
        let waited = py.detach(|| match rx.lock() {
            Ok(rx) => rx.recv_timeout(SIGNAL_POLL),
            Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
        });
        match waited {
            Ok(value) => return Ok(value),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::SeqCst);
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
    let cancel = Arc::new(AtomicBool::new(false));
    let callback = prepared.callback.clone();
    let done = interruptible(py, &cancel, move || {
        let outcome = run(&prepared);
        (prepared, outcome)
    });
    if done.is_err() {
        if let Some(c) = callback {
            c.cancel();
        }
    }
    done
}
