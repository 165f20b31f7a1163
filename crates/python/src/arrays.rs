//! numpy arrays from Python, checked before any of their numbers is used: a numpy array (not a
//! list), the dtype asked for, the shape, C-contiguous, and finite where the caller says so. Each
//! failure is a `ValueError` naming the argument and what to do about it.

use numpy::{
    Element, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A pose as Python sees it: `(x, y, theta)`.
pub type PoseTuple = (f64, f64, f64);

/// One dimension of an expected shape: any length, or exactly this one.
#[derive(Clone, Copy)]
pub enum Dim {
    Any,
    Is(usize),
}

fn shape_text(dims: &[Dim]) -> String {
    let parts: Vec<String> = dims
        .iter()
        .map(|d| match d {
            Dim::Any => "N".to_string(),
            Dim::Is(n) => n.to_string(),
        })
        .collect();
    format!("({})", parts.join(", "))
}

/// `obj` as a read-only `T` array of shape `dims`, or a `ValueError` naming `name`.
pub fn checked<'py, T: Element>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    dtype_name: &str,
    dims: &[Dim],
) -> PyResult<PyReadonlyArrayDyn<'py, T>> {
    let py = obj.py();
    let Ok(untyped) = obj.cast::<PyUntypedArray>() else {
        let type_name = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        return Err(PyValueError::new_err(format!(
            "{name}: expected a numpy array of {dtype_name}, got {type_name} (use np.asarray(..., dtype=np.{dtype_name}))"
        )));
    };
    if !untyped.dtype().is_equiv_to(&numpy::dtype::<T>(py)) {
        return Err(PyValueError::new_err(format!(
            "{name}: dtype {}, expected {dtype_name} (use .astype(np.{dtype_name}))",
            untyped.dtype()
        )));
    }
    let shape = untyped.shape();
    let fits = shape.len() == dims.len()
        && shape.iter().zip(dims).all(|(&s, d)| match d {
            Dim::Any => true,
            Dim::Is(n) => s == *n,
        });
    if !fits {
        return Err(PyValueError::new_err(format!("{name}: shape {shape:?}, expected {}", shape_text(dims))));
    }
    if !untyped.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "{name}: the array is not C-contiguous (a slice or a transpose); use np.ascontiguousarray({name})"
        )));
    }
    let typed =
        obj.cast::<PyArrayDyn<T>>().map_err(|_| PyValueError::new_err(format!("{name}: not a {dtype_name} array")))?;
    typed.try_readonly().map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// The values of a checked array (C-contiguous, so always a slice).
pub fn values<'a, T: Element>(a: &'a PyReadonlyArrayDyn<'_, T>, name: &str) -> PyResult<&'a [T]> {
    a.as_slice().map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// A `ValueError` for the first non-finite value of `values`, which has rows of `row_len`.
pub fn require_finite<T: Copy + Into<f64>>(values: &[T], row_len: usize, name: &str) -> PyResult<()> {
    match values.iter().position(|&v| !v.into().is_finite()) {
        None => Ok(()),
        Some(k) => {
            let v: f64 = values[k].into();
            let at = if row_len > 1 { format!("[{}, {}]", k / row_len, k % row_len) } else { format!("[{k}]") };
            Err(PyValueError::new_err(format!("{name}{at} is {v}: every value must be finite")))
        }
    }
}

/// A finite `f64` argument.
pub fn finite(v: f64, name: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!("{name} is {v}: it must be finite")))
    }
}

/// A pose `(x, y, theta)`: a tuple of three numbers or a float64 array of shape (3,), finite.
pub fn pose(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<slamcorr_geom::Pose2> {
    let (x, y, theta) = match obj.extract::<(f64, f64, f64)>() {
        Ok(t) => t,
        Err(_) => {
            let a = checked::<f64>(obj, name, "float64", &[Dim::Is(3)])?;
            let v = values(&a, name)?;
            (v[0], v[1], v[2])
        }
    };
    for (v, part) in [(x, "x"), (y, "y"), (theta, "theta")] {
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!("{name}: {part} is {v}: a pose must be finite")));
        }
    }
    Ok(slamcorr_geom::Pose2::new(x, y, theta))
}
