//! Pickling: every result class and `Aircraft` reduce to `flexair._unpickle(class, data)`,
//! where `data` is one format-version byte ([`VERSION`]) followed by the object's state in
//! CBOR (serde; f64 values exactly, NaN and infinities included). Bytes of another version are
//! refused with a message naming both versions.

use crate::errors::{flexair_error, guard};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Version of the pickled state's layout. Raise it whenever a pickled state changes.
pub const VERSION: u8 = 1;

/// `VERSION` followed by the CBOR of `state`.
pub fn dumps<T: Serialize + ?Sized>(state: &T) -> Result<Vec<u8>, String> {
    let mut out = vec![VERSION];
    ciborium::into_writer(state, &mut out).map_err(|e| e.to_string())?;
    Ok(out)
}

/// The state of `class` from [`dumps`] bytes; a `FlexairError` for bytes of another version
/// or damaged bytes.
pub fn loads<T: DeserializeOwned>(py: Python<'_>, class: &str, data: &[u8]) -> PyResult<T> {
    match data.first() {
        None => Err(flexair_error(
            py,
            format!("cannot unpickle flexair.{class}: no data"),
        )),
        Some(&v) if v != VERSION => Err(flexair_error(
            py,
            format!(
                "cannot unpickle flexair.{class}: the data has pickle format version {v}, this flexair {} reads version {VERSION} (pickle and unpickle with the same flexair version)",
                env!("CARGO_PKG_VERSION")
            ),
        )),
        Some(_) => ciborium::from_reader(&data[1..]).map_err(|e| {
            flexair_error(
                py,
                format!("cannot unpickle flexair.{class}: damaged data ({e})"),
            )
        }),
    }
}

/// `(flexair._unpickle, (class, data))`, the value of a `__reduce__` (`flexair._unpickle` is
/// a Python function, so that pickle finds it by its module `flexair`).
pub fn reduce<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    class: &str,
    state: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let data = dumps(state)
        .map_err(|e| flexair_error(py, format!("cannot pickle flexair.{class}: {e}")))?;
    reduce_bytes(py, class, &data)
}

/// [`reduce`] of bytes made by [`dumps`].
pub fn reduce_bytes<'py>(py: Python<'py>, class: &str, data: &[u8]) -> PyResult<Bound<'py, PyAny>> {
    let f = py.import("flexair")?.getattr("_unpickle")?;
    let args = PyTuple::new(
        py,
        [
            class.into_pyobject(py)?.into_any(),
            PyBytes::new(py, data).into_any(),
        ],
    )?;
    Ok(PyTuple::new(py, [f, args.into_any()])?.into_any())
}

/// Rebuild a pickled flexair object (the target of every `__reduce__`; not part of the API).
#[pyfunction]
pub fn _unpickle(py: Python<'_>, class: &str, data: &[u8]) -> PyResult<Py<PyAny>> {
    guard(py, || {
        Ok(match class {
            "Aircraft" => crate::aircraft::PyAircraft::from_pickle(py, data)?
                .into_pyobject(py)?
                .into_any()
                .unbind(),
            "OperatingPoint" => crate::results::PyOperatingPoint::from_pickle(py, data)?
                .into_pyobject(py)?
                .into_any()
                .unbind(),
            "LinearModel" => crate::results::PyLinearModel::from_pickle(py, data)?
                .into_pyobject(py)?
                .into_any()
                .unbind(),
            "SimResult" => crate::results::PySimResult::from_pickle(py, data)?
                .into_pyobject(py)?
                .into_any()
                .unbind(),
            "FlutterResult" => {
                let (json, logs): (serde_json::Value, Vec<String>) =
                    loads(py, "FlutterResult", data)?;
                crate::flutter::PyFlutterResult { json, logs }
                    .into_pyobject(py)?
                    .into_any()
                    .unbind()
            }
            other => {
                return Err(flexair_error(
                    py,
                    format!("cannot unpickle flexair.{other}: not a picklable flexair class"),
                ));
            }
        })
    })
}

/// A hash of numbers by their bits (for `__hash__` of objects compared bit for bit).
pub fn hash_bits(v: &[f64]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for x in v {
        x.to_bits().hash(&mut h);
    }
    h.finish()
}
