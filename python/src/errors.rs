//! ctopp's exceptions, the mapping from library (and CLI) errors onto them, and its warnings.
//!
//! Every exception derives from `ctopp.Error`, itself a `ValueError`; the message is the
//! library's located message, unchanged.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;
use pyo3::{create_exception, PyErr};

create_exception!(
    ctopp,
    Error,
    PyValueError,
    "Base class of ctopp's errors (a ValueError): bad input, unreachable or singular paths, infeasible limits, solver failures. The message says where (which s, joint, field) and what to change."
);
create_exception!(
    ctopp,
    InfeasibleError,
    Error,
    "No timing of the path satisfies the limits. Attributes: s (first path parameter where no speed is feasible, or None), joint (0-based index of the joint whose limit binds, or None), limit ('torque', 'velocity', 'acceleration', 'boundary speed', or None), detail (text)."
);
create_exception!(
    ctopp,
    PathError,
    Error,
    "The path cannot be followed: a tool pose out of reach or a singular configuration. Attributes: s, point (x, y, z, yaw)."
);
create_exception!(
    ctopp,
    UrdfError,
    Error,
    "A URDF file or one of its elements cannot be used as given. Attribute: at (the element)."
);
create_exception!(
    ctopp,
    SolverError,
    Error,
    "The numerical solver stopped without a certified answer either way. Attributes: solver, status."
);

/// Sets attributes on a freshly created exception (they are plain instance attributes).
fn with_attrs<'py>(py: Python<'py>, err: PyErr, attrs: &[(&str, Bound<'py, PyAny>)]) -> PyErr {
    let value = err.value(py);
    for (name, v) in attrs {
        // Setting an attribute on a new exception instance cannot fail in practice; if it did,
        // the exception would still carry its message.
        let _ = value.setattr(*name, v);
    }
    err
}

/// The Python exception for a library error.
pub fn to_py(py: Python<'_>, e: &ctopp::Error) -> PyErr {
    to_py_with_message(py, e, e.to_string())
}

/// `v` as a Python object (`None` in the impossible case that the conversion fails).
fn any<'py, T: IntoPyObject<'py>>(py: Python<'py>, v: T) -> Bound<'py, PyAny> {
    v.into_bound_py_any(py)
        .unwrap_or_else(|_| py.None().into_bound(py))
}

/// The Python exception for a library error, with `message` (e.g. with the CLI's context).
pub fn to_py_with_message(py: Python<'_>, e: &ctopp::Error, message: String) -> PyErr {
    use ctopp::Error as E;
    match e {
        E::Infeasible(at) => with_attrs(
            py,
            InfeasibleError::new_err(message),
            &[
                ("s", any(py, at.s)),
                ("joint", any(py, at.joint)),
                ("limit", any(py, at.limit.to_string())),
                ("detail", any(py, at.detail.clone())),
            ],
        ),
        E::InfeasibleUnlocated { .. } => with_attrs(
            py,
            InfeasibleError::new_err(message),
            &[
                ("s", any(py, None::<f64>)),
                ("joint", any(py, None::<usize>)),
                ("limit", any(py, None::<String>)),
                ("detail", any(py, None::<String>)),
            ],
        ),
        E::Unreachable { s, point, .. } | E::Singular { s, point, .. } => with_attrs(
            py,
            PathError::new_err(message),
            &[("s", any(py, *s)), ("point", any(py, point.to_vec()))],
        ),
        E::Urdf { at, .. } => with_attrs(
            py,
            UrdfError::new_err(message),
            &[("at", any(py, at.clone()))],
        ),
        E::SolverFailed { solver, status, .. } => with_attrs(
            py,
            SolverError::new_err(message),
            &[
                ("solver", any(py, solver.to_string())),
                ("status", any(py, status.to_string())),
            ],
        ),
        E::InvalidInput { field, .. } => with_attrs(
            py,
            Error::new_err(message),
            &[("field", any(py, field.clone()))],
        ),
        E::ToolPose { s, position, .. } => with_attrs(
            py,
            PathError::new_err(message),
            &[("s", any(py, *s)), ("point", any(py, position.to_vec()))],
        ),
        E::Unsupported { solver, .. } => with_attrs(
            py,
            Error::new_err(message),
            &[
                ("field", any(py, "solver")),
                ("solver", any(py, solver.to_string())),
            ],
        ),
        E::Numerical { stage, .. } => with_attrs(
            py,
            SolverError::new_err(message),
            &[
                ("solver", any(py, stage.to_string())),
                ("status", any(py, "numerical failure")),
            ],
        ),
        E::Io { path, reason } => io_error(path, reason, message),
        // Kinds added to the library later: still a ctopp.Error with the library's message.
        _ => Error::new_err(message),
    }
}

/// A file that cannot be read: Python's own `FileNotFoundError` / `PermissionError` /
/// `OSError`, with the path as its `filename`. A file that was read but is unusable (too
/// large, not UTF-8) has no OS error number: an `OSError` with the message alone (which
/// names the file), never "[Errno 0]".
pub fn io_error(path: &std::path::Path, e: &std::io::Error, message: String) -> PyErr {
    use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError};
    let Some(errno) = e.raw_os_error() else {
        // (No `filename` either: with one, OSError's text becomes "[Errno None] None: …".)
        return PyOSError::new_err(message);
    };
    let args = (errno, message, path.display().to_string());
    match e.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(args),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(args),
        _ => PyOSError::new_err(args),
    }
}

/// The Python exception for a CLI error (problem files, output folders): the library error in
/// its chain decides the class; the message is the whole chain, as the CLI prints it.
pub fn anyhow_to_py(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    let message = e
        .chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ");
    if let Some(lib) = e.chain().find_map(|c| c.downcast_ref::<ctopp::Error>()) {
        return to_py_with_message(py, lib, message);
    }
    match e.chain().find_map(|c| c.downcast_ref::<std::io::Error>()) {
        Some(io) => io_error(std::path::Path::new(""), io, message),
        None => Error::new_err(message),
    }
}

/// A `ctopp.Error` for input the bindings check themselves (shapes, keyword values).
pub fn invalid(field: &str, why: impl std::fmt::Display) -> PyErr {
    Python::attach(|py| to_py(py, &ctopp::Error::invalid(field, why.to_string())))
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add("PathError", py.get_type::<PathError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    Ok(())
}

/// Adds a note to an exception (PEP 678, shown under its traceback) where Python has notes
/// (3.11 and later); on 3.10 the exception stays as it is.
pub fn add_note(py: Python<'_>, err: &PyErr, note: String) {
    let value = err.value(py);
    if value.hasattr("add_note").unwrap_or(false) {
        let _ = value.call_method1("add_note", (note,));
    }
}

/// Issues each warning with Python's `warnings.warn` (UserWarning).
pub fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    if warnings.is_empty() {
        return Ok(());
    }
    let warn = py.import("warnings")?.getattr("warn")?;
    for w in warnings {
        warn.call1((format!("ctopp: {w}"),))?;
    }
    Ok(())
}
