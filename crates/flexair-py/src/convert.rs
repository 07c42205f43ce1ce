//! Conversions between Python objects and core types, all in one place.

use crate::errors::invalid;
use flexair_core::model::Signals;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList};

/// A `serde_json::Value` as plain Python objects (dict, list, float, int, str, bool, None).
pub fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any().unbind()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any().unbind()
            } else {
                n.as_f64()
                    .unwrap_or(f64::NAN)
                    .into_pyobject(py)?
                    .into_any()
                    .unbind()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// Any serializable core value as plain Python objects.
pub fn to_py<T: serde::Serialize>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    json_to_py(py, &serde_json::to_value(v).unwrap_or_default())
}

/// `{name: value}` in signal order.
pub fn named<'py>(py: Python<'py>, s: &Signals, v: &[f64]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (sig, x) in s.signals.iter().zip(v) {
        d.set_item(&sig.name, *x)?;
    }
    Ok(d)
}

/// A 1-D float array (copied).
pub fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A row-major `rows x cols` buffer as a 2-D array (the buffer is moved, not copied).
pub fn array2(
    py: Python<'_>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let a = Array2::from_shape_vec((rows, cols), v)
        .map_err(|e| PyTypeError::new_err(format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py))
}

/// `numpy.asarray(obj, dtype=float64)` as an n-D array, or an `InputError` naming `what`.
fn as_float_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let asarray = ASARRAY.import(py, "numpy", "ascontiguousarray")?;
    let arr = asarray.call1((obj, "float64")).map_err(|e| {
        invalid(
            py,
            what,
            format!("expected an array of numbers: {}", e.value(py)),
        )
    })?;
    arr.cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| invalid(py, what, "expected an array of numbers"))
}

/// A vector of `n` numbers from any array-like (numpy array, list, tuple).
pub fn vector(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &str,
    n: usize,
    hint: &str,
) -> PyResult<Vec<f64>> {
    let a = as_float_array(py, obj, what)?;
    if a.ndim() != 1 || a.len() != n {
        return Err(invalid(
            py,
            what,
            format!(
                "expected shape ({n},) ({hint}), found shape {:?}",
                a.shape()
            ),
        ));
    }
    Ok(a.readonly()
        .as_slice()
        .map(|s| s.to_vec())
        .unwrap_or_else(|_| a.to_vec().unwrap_or_default()))
}

/// A row-major `rows x cols` matrix from any 2-D array-like.
pub fn matrix(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &str,
    rows: usize,
    cols: usize,
    hint: &str,
) -> PyResult<Vec<f64>> {
    let a = as_float_array(py, obj, what)?;
    if a.ndim() != 2 || a.shape() != [rows, cols] {
        return Err(invalid(
            py,
            what,
            format!(
                "expected shape ({rows}, {cols}) ({hint}), found shape {:?}",
                a.shape()
            ),
        ));
    }
    Ok(a.readonly()
        .as_slice()
        .map(|s| s.to_vec())
        .unwrap_or_else(|_| a.to_vec().unwrap_or_default()))
}

/// A Python value (dict with string keys, list, tuple, str, bool, int, float, None, numpy
/// scalars and arrays) as a `serde_json::Value`, the way the core's loaders take a file's
/// structure. Errors name the path inside `what`, e.g. `aircraft dict: modes[0].frequency_hz`.
pub fn py_to_json(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<serde_json::Value> {
    to_json(py, obj, what, "")
}

fn to_json(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    what: &str,
    path: &str,
) -> PyResult<serde_json::Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyString, PyTuple};
    use serde_json::Value;
    let here = || {
        if path.is_empty() {
            what.to_string()
        } else {
            format!("{what}: {path}")
        }
    };
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.cast::<PyInt>().is_ok() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        return Err(invalid(
            py,
            here(),
            format!(
                "integer {} is out of range (at most 64 bits)",
                obj.repr().map(|r| r.to_string()).unwrap_or_default()
            ),
        ));
    }
    if obj.cast::<PyFloat>().is_ok() {
        let v: f64 = obj.extract()?;
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| invalid(py, here(), format!("expected a finite number, found {v}")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Err(invalid(
                    py,
                    here(),
                    format!(
                        "keys must be strings, found {}",
                        k.repr().map(|r| r.to_string()).unwrap_or_default()
                    ),
                ));
            };
            let key = key.to_cow()?.into_owned();
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            m.insert(key, to_json(py, &v, what, &sub)?);
        }
        return Ok(Value::Object(m));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(to_json(py, &v?, what, &format!("{path}[{i}]"))?);
        }
        return Ok(Value::Array(a));
    }
    // numpy scalars and arrays: their plain Python value.
    if let Ok(tolist) = obj.getattr("tolist")
        && let Ok(v) = tolist.call0()
        && !v.is(obj)
    {
        return to_json(py, &v, what, path);
    }
    Err(invalid(
        py,
        here(),
        format!(
            "expected a dict, list, string, number, bool or None, found {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ),
    ))
}

/// The `environment=` keyword: a dict with the keys of a scenario file's `[environment]`
/// (checked by the core; errors name the field path inside the dict).
pub fn environment(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<flexair_core::sim::scenario::EnvironmentSpec>> {
    use crate::errors::IntoPyResult;
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if obj.cast::<PyDict>().is_err() {
        return Err(invalid(
            py,
            "environment",
            "expected a dict with the keys of a scenario file's [environment] (atmosphere, gravity_m_s2, gravity, wind_n_m_s, gusts, turbulence)",
        ));
    }
    let v = py_to_json(py, obj, "environment")?;
    flexair_core::sim::scenario::environment_from_value(&v)
        .py(py)
        .map(Some)
}

/// One row of a real eigenvalue table from Python: (mode, extraction order, eigenvalue,
/// radians, cycles, generalized mass, generalized stiffness).
pub type EigenvalueRow = (u64, u64, f64, f64, f64, f64, f64);
/// One eigenvector from Python: (mode, [(grid, [T1, T2, T3, R1, R2, R3]), ...]).
pub type EigenvectorRows = (u64, Vec<(u64, [f64; 6])>);

/// The arguments of `_import_nastran` as the core's request: the modes from the F06 file or
/// from the given rows (their listing lines 0), the defaults of `flexair import nastran`.
#[allow(clippy::too_many_arguments)]
pub fn nastran_request(
    py: Python<'_>,
    out: std::path::PathBuf,
    f06: Option<std::path::PathBuf>,
    eigenvalues: Option<Vec<EigenvalueRow>>,
    eigenvectors: Option<Vec<EigenvectorRows>>,
    modes_source: Option<String>,
    grid_positions: Option<std::collections::BTreeMap<u64, [f64; 3]>>,
    positions_source: Option<String>,
    grids: Option<Vec<u64>>,
    op4: Option<std::path::PathBuf>,
    op4_name: Option<String>,
    mkaero: Option<Vec<(f64, Vec<f64>)>>,
    refc: Option<f64>,
    rigid_modes: Option<usize>,
    damping: f64,
    symmetry: Option<String>,
    basic_frame: Option<String>,
    name: Option<String>,
) -> PyResult<flexair_core::nastran::import::NastranImport> {
    use crate::errors::IntoPyResult;
    use flexair_core::nastran::f06::{F06Eigenvalue, F06Eigenvector, F06GridValues, F06Modes};
    use flexair_core::nastran::import::{BasicFrame, GIVEN_POSITIONS, NastranImport, read_f06};
    let (modes, source, stem) = match (&f06, eigenvalues) {
        (Some(p), None) => (
            py.detach(|| read_f06(p)).py(py)?,
            p.display().to_string(),
            p.file_stem().map(|s| s.to_string_lossy().into_owned()),
        ),
        (None, Some(rows)) => {
            let eigenvalues = rows
                .into_iter()
                .map(|r| F06Eigenvalue {
                    mode: r.0,
                    extraction_order: r.1,
                    eigenvalue: r.2,
                    radians: r.3,
                    cycles: r.4,
                    generalized_mass: r.5,
                    generalized_stiffness: r.6,
                    line: 0,
                })
                .collect();
            let eigenvectors = eigenvectors
                .unwrap_or_default()
                .into_iter()
                .map(|(mode, g)| F06Eigenvector {
                    mode,
                    eigenvalue: None,
                    grids: g
                        .into_iter()
                        .map(|(id, values)| F06GridValues {
                            id,
                            values,
                            line: 0,
                        })
                        .collect(),
                    line: 0,
                })
                .collect();
            let src = modes_source.clone().unwrap_or_else(|| "<modes>".into());
            let stem = std::path::Path::new(&src)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned());
            (
                F06Modes {
                    eigenvalues,
                    eigenvectors,
                },
                src,
                stem,
            )
        }
        _ => {
            return Err(invalid(
                py,
                "from_nastran",
                "give the modes either as an F06 file (f06=) or from an OP2 file (op2=)",
            ));
        }
    };
    let basic_frame = match basic_frame.as_deref().unwrap_or("structural") {
        "structural" => BasicFrame::Structural,
        "body" => BasicFrame::Body,
        other => {
            return Err(invalid(
                py,
                "basic_frame",
                format!("`{other}`: expected \"structural\" (x aft, y right, z up) or \"body\""),
            ));
        }
    };
    Ok(NastranImport {
        modes,
        modes_source: modes_source.unwrap_or(source),
        grid_positions: grid_positions.unwrap_or_default(),
        positions_source: positions_source.unwrap_or_else(|| GIVEN_POSITIONS.into()),
        grids: grids.unwrap_or_default(),
        op4,
        op4_name: op4_name.unwrap_or_else(|| "QHH".into()),
        mkaero: mkaero.unwrap_or_default(),
        refc,
        rigid_modes,
        damping,
        symmetry: symmetry.unwrap_or_else(|| "symmetric".into()),
        basic_frame,
        name: name.or(stem).unwrap_or_else(|| "nastran".into()),
        out,
    })
}
