//! `ctopp.solve_many`: many problems solved in parallel on a rayon pool, the GIL released.

use ctopp::Cancel;
use pyo3::prelude::*;
use pyo3::types::PyList;
use rayon::prelude::*;

use crate::errors::invalid;
use crate::problem::{preparer, PyProblem};
use crate::solution::finish;
use crate::solve::{interruptible, run_with, Prepared, Solved};

/// Solves many problems in parallel and returns their solutions in order.
///
/// The problems run on `workers` threads with the GIL released: by default one per core, and
/// never more than the cores or the problems (a larger `workers` is capped to that); a
/// problem with a callback robot takes the GIL for each call of its function, so such problems
/// gain little from threads (use processes, e.g. Dask, for them). With errors="raise" (default)
/// the first failing problem's exception is raised (with a note naming its index); with
/// errors="return" the list holds the exception in place of that problem's solution.
/// Ctrl-C raises KeyboardInterrupt at once: the solves under way stop, the others are skipped.
#[pyfunction]
#[pyo3(signature = (problems, workers=None, errors="raise"))]
pub fn solve_many<'py>(
    py: Python<'py>,
    problems: Bound<'py, PyAny>,
    workers: Option<usize>,
    errors: &str,
) -> PyResult<Bound<'py, PyList>> {
    let raise = match errors {
        "raise" => true,
        "return" => false,
        other => {
            return Err(invalid(
                "errors",
                format!("must be \"raise\" or \"return\", got \"{other}\""),
            ))
        }
    };
    let handles: Vec<Bound<'py, PyProblem>> = problems
        .try_iter()?
        .map(|item| item.and_then(|p| p.cast_into::<PyProblem>().map_err(PyErr::from)))
        .collect::<PyResult<_>>()?;
    let prepared: Vec<Prepared> = handles.iter().map(|h| h.get().prepare(py)).collect();
    let threads = worker_count(workers, prepared.len())?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| invalid("workers", e.to_string()))?;
    let cancel = Cancel::new();
    let callbacks: Vec<_> = prepared.iter().filter_map(|p| p.callback.clone()).collect();
    let token = cancel.clone();
    let (prepared, outcomes) = interruptible(py, &cancel, &callbacks, move || {
        let outcomes: Vec<ctopp::Result<Solved>> = pool.install(|| {
            prepared
                .par_iter()
                // Ctrl-C: the solves under way stop at their next check, the others are skipped.
                .map(|p| run_with(p, &token))
                .collect()
        });
        (prepared, outcomes)
    })?;
    let out = PyList::empty(py);
    for (i, ((handle, prepared), outcome)) in
        handles.into_iter().zip(prepared).zip(outcomes).enumerate()
    {
        match finish(py, &handle, preparer(&handle), prepared, outcome) {
            Ok(solution) => out.append(solution)?,
            Err(e) if raise => {
                crate::errors::add_note(py, &e, format!("raised by problem {i} of solve_many"));
                return Err(e);
            }
            Err(e) => out.append(e.value(py))?,
        }
    }
    Ok(out)
}

/// Threads for `problems` problems: `workers` (default: the cores), capped to the cores and to
/// the problems, since more threads than either only add memory and switching.
fn worker_count(workers: Option<usize>, problems: usize) -> PyResult<usize> {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    match workers {
        Some(0) => Err(invalid(
            "workers",
            "must be at least 1 (or None for one per core)",
        )),
        Some(n) => Ok(n.min(cores).min(problems.max(1))),
        None => Ok(cores.min(problems.max(1))),
    }
}
