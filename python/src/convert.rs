//! numpy ⇄ Rust conversions. Inputs accept anything array-like (lists, tuples, arrays of any
//! numeric dtype); outputs are float64 numpy arrays.

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;

use crate::errors::invalid;

/// Three arrays of one path point: `(q, q', q'')` or `(pose, pose', pose'')`.
pub type Triple<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// A 1-D array-like as a vector; the error names `field`.
pub fn vector(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<f64>> {
    let array: PyArrayLike1<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| invalid(field, format!("must be a 1-D sequence of numbers ({e})")))?;
    Ok(array.as_array().to_vec())
}

/// An optional 1-D array-like (`None` stays `None`).
pub fn optional_vector(obj: Option<&Bound<'_, PyAny>>, field: &str) -> PyResult<Option<Vec<f64>>> {
    match obj {
        Some(o) if !o.is_none() => vector(o, field).map(Some),
        _ => Ok(None),
    }
}

/// A fixed-length array-like, e.g. a 3-vector.
pub fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<[f64; N]> {
    let v = vector(obj, field)?;
    v.as_slice()
        .try_into()
        .map_err(|_| invalid(field, format!("must have {N} values, got {}", v.len())))
}

/// A 2-D array-like as its rows.
pub fn rows(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<Vec<f64>>> {
    let array: PyArrayLike2<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
        invalid(
            field,
            format!("must be a 2-D array (one row per point, one column per joint) ({e})"),
        )
    })?;
    Ok(array
        .as_array()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect())
}

/// A 1-D array-like of any numeric dtype as a float64 numpy array; the error names `field`.
pub fn float_array1<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(PyArray1::from_vec(obj.py(), vector(obj, field)?))
}

/// A 2-D array-like of any numeric dtype as a float64 numpy array; the error names `field`.
pub fn float_array2<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let array: PyArrayLike2<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| invalid(field, format!("must be a 2-D array of numbers ({e})")))?;
    Ok(array.as_array().to_owned().into_pyarray(obj.py()))
}

/// A float64 vector as a new numpy array.
pub fn array1<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// Row-major data with `cols` columns as a new `(len / cols, cols)` numpy array.
pub fn array2<'py>(
    py: Python<'py>,
    values: &[f64],
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = values.len().checked_div(cols).unwrap_or(0);
    let array = Array2::from_shape_vec((rows, cols), values.to_vec())
        .map_err(|e| invalid("array", e.to_string()))?;
    Ok(array.into_pyarray(py))
}
