//! `Aircraft.flutter` and `Aircraft.fit_aero`: the core's flutter job
//! ([`flexair_core::flutter::job`]) and GAF fit ([`flexair_core::unsteady_fit`]), the same calls
//! as `flexair flutter` and `flexair fit-aero`; `FlutterResult` is a read-only view of the JSON
//! report that `flexair flutter --json` prints (built by the same core function).

use crate::convert::{array1, array2, json_to_py};
use crate::errors::{IntoPyResult, guard, invalid};
use flexair_core::flutter::job::{self, FlutterJob, Method, Speeds, Verify};
use flexair_core::flutter::worst::{ParameterRange, VerifySettings};
use flexair_core::flutter::{FlutterOptions, plots};
use flexair_core::run::LogTarget;
use flexair_core::spec::load::Format;
use flexair_core::{Error, LoadedAircraft};
use numpy::{Complex64, PyArray1, PyArray2};
use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Numbers of a `speeds`, `mach` or `gain_sweep` argument: a string `START:STOP:STEP` (as the
/// CLI flag), one number or a sequence of numbers.
pub fn range_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(s) = obj.cast::<PyString>() {
        return job::parse_range(what, &s.to_cow()?).py(py);
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(vec![v]);
    }
    let v: Vec<f64> = obj.extract().map_err(|_| {
        invalid(
            py,
            what,
            "expected \"START:STOP:STEP\", a number or a sequence of numbers",
        )
    })?;
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(invalid(
            py,
            what,
            format!("expected finite numbers, found {x}"),
        ));
    }
    Ok(v)
}

/// Every argument of `Aircraft.flutter` (the flags of `flexair flutter`).
#[derive(Debug)]
pub struct FlutterArgs {
    pub altitude: f64,
    pub speeds: Option<Vec<f64>>,
    pub mach: Option<Vec<f64>>,
    pub clamped: bool,
    pub open_loop: bool,
    pub method: String,
    pub gain_sweep: Option<Vec<f64>>,
    pub law: Option<String>,
    pub worst_case: Vec<String>,
    pub verify: bool,
    pub verify_prefix: String,
    pub verify_dt: f64,
    pub tolerance: f64,
    pub threads: usize,
    pub eigensolver: String,
    pub strict: bool,
    pub plot: Option<PathBuf>,
    pub root_locus: Option<PathBuf>,
    pub environment: flexair_core::sim::scenario::EnvironmentSpec,
    /// The aircraft file as named in the report and in the verification logs.
    pub file: String,
    /// The aircraft file itself (protected from being overwritten), when loaded from a file.
    pub path: Option<PathBuf>,
    /// Attachment name of the verification logs.
    pub attachment_name: String,
    /// The call, recorded in the verification logs.
    pub command_line: String,
}

/// The job of `a`, with every check of the CLI made before any work (files to be written, the
/// verification's step count).
fn job_of(a: &FlutterArgs) -> Result<FlutterJob, Error> {
    let speeds = match (&a.speeds, &a.mach) {
        (Some(s), None) => Speeds::True(s.clone()),
        (None, Some(m)) => Speeds::Mach(m.clone()),
        _ => return Err(Error::invalid("speeds", "give speeds or mach (not both)")),
    };
    let gain_sweep = match (&a.gain_sweep, &a.law) {
        (Some(g), Some(law)) => Some((law.clone(), g.clone())),
        (None, None) => None,
        (Some(_), None) => return Err(Error::invalid("gain_sweep", "needs law=NAME")),
        (None, Some(_)) => {
            return Err(Error::invalid(
                "law",
                "is the control law of gain_sweep (give gain_sweep too)",
            ));
        }
    };
    let method = match a.method.as_str() {
        "ss" => Method::StateSpace,
        "pk" => Method::Pk,
        "both" => Method::Both,
        m => {
            return Err(Error::invalid(
                "method",
                format!("expected \"ss\", \"pk\" or \"both\", found {m:?}"),
            ));
        }
    };
    let protected: Vec<(&Path, &str)> = a
        .path
        .iter()
        .map(|p| (p.as_path(), "the aircraft file"))
        .collect();
    for (what, p) in [("plot", &a.plot), ("root_locus", &a.root_locus)] {
        if let Some(p) = p {
            if !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg")) {
                return Err(Error::invalid(
                    what,
                    format!("`{}`: expected a file name ending in .svg", p.display()),
                ));
            }
            flexair_core::run::check_output(what, p, &protected)?;
        }
    }
    let verify = if a.verify {
        // A verification run lasts at most 120 s (docs/flutter.md, section 5).
        let steps = 120.0 / a.verify_dt;
        let limit = flexair_core::run::MAX_STEPS as f64;
        if a.verify_dt > 0.0 && steps > limit {
            return Err(Error::invalid(
                "verify_dt",
                format!(
                    "a verification run of up to 120 s at dt {} s would take up to {steps:.2e} steps, more than the limit of {limit:.0}; take a longer step",
                    job::num(a.verify_dt)
                ),
            ));
        }
        for tag in ["below", "above"] {
            let log = PathBuf::from(format!("{}-{tag}.mcap", a.verify_prefix));
            flexair_core::run::check_output("verify_prefix", &log, &protected)?;
        }
        Some(Verify {
            settings: VerifySettings {
                dt: a.verify_dt,
                ..Default::default()
            },
            logs: Some((
                a.verify_prefix.clone(),
                LogTarget {
                    path: PathBuf::new(),
                    command_line: a.command_line.clone(),
                    aircraft_file: a.file.clone(),
                    attachment_name: a.attachment_name.clone(),
                },
            )),
        })
    } else {
        None
    };
    Ok(FlutterJob {
        method,
        speeds,
        gain_sweep,
        open_loop: a.open_loop,
        options: FlutterOptions {
            clamped: a.clamped,
            tolerance: a.tolerance,
            threads: a.threads,
            eigensolver: a.eigensolver.parse()?,
            strict: a.strict,
            environment: flexair_core::run::steady_environment(&a.environment)?,
            ..FlutterOptions::at_altitude(a.altitude)
        },
        worst_case: a
            .worst_case
            .iter()
            .map(|s| ParameterRange::parse(s))
            .collect::<Result<_, _>>()?,
        verify,
    })
}

/// Run the analysis of `a` (GIL released) and write the plots asked for.
pub fn flutter(
    py: Python<'_>,
    aircraft: &LoadedAircraft,
    a: &FlutterArgs,
) -> PyResult<PyFlutterResult> {
    let job = job_of(a).py(py)?;
    let json = py
        .detach(|| -> Result<Value, Error> {
            let report = job::run(aircraft, &job)?;
            if let Some(p) = &a.plot {
                flexair_core::run::write_atomic(
                    p,
                    plots::vg_vf(&report.result, &report.title).as_bytes(),
                )?;
            }
            if let Some(p) = &a.root_locus {
                flexair_core::run::write_atomic(
                    p,
                    plots::root_locus(&report.result, &report.title).as_bytes(),
                )?;
            }
            let mut j = job::to_json(&report, &a.file);
            if !report.logs.is_empty() {
                // Not part of the CLI's JSON (it prints the log names): kept apart.
                let logs: Vec<String> = report
                    .logs
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect();
                j["__logs"] = serde_json::json!(logs);
            }
            Ok(j)
        })
        .py(py)?;
    Ok(PyFlutterResult::from_json(json))
}

/// The result of `Aircraft.flutter`: the report of `flexair flutter --json` (`to_dict()`,
/// `to_json()`) with the sweep as arrays and as a `pandas.DataFrame`.
#[pyclass(frozen, module = "flexair", name = "FlutterResult")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyFlutterResult {
    /// The CLI's JSON report.
    pub json: Value,
    /// Verification logs written.
    pub logs: Vec<String>,
}

impl PyFlutterResult {
    /// From the report (a `__logs` entry is taken out).
    pub fn from_json(mut json: Value) -> Self {
        let logs = json
            .as_object_mut()
            .and_then(|o| o.remove("__logs"))
            .and_then(|v| serde_json::from_value(v).ok())
            .unwrap_or_default();
        Self { json, logs }
    }

    fn get(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        json_to_py(py, self.json.get(key).unwrap_or(&Value::Null))
    }

    fn points(&self) -> &[Value] {
        self.json
            .get("sweep")
            .and_then(Value::as_array)
            .map(Vec::as_slice)
            .unwrap_or(&[])
    }

    /// A number of the sweep (null: NaN).
    fn number(v: Option<&Value>) -> f64 {
        v.and_then(Value::as_f64).unwrap_or(f64::NAN)
    }

    fn column(&self, key: &str) -> Vec<f64> {
        self.points()
            .iter()
            .map(|p| Self::number(p.get(key)))
            .collect()
    }

    /// A mode quantity, points x modes, row-major.
    fn per_mode(&self, key: &str) -> Vec<f64> {
        let n = self.mode_names().len();
        let mut out = Vec::with_capacity(self.points().len() * n);
        for p in self.points() {
            let modes = p.get("modes").and_then(Value::as_array);
            for j in 0..n {
                out.push(Self::number(
                    modes.and_then(|m| m.get(j)).and_then(|m| m.get(key)),
                ));
            }
        }
        out
    }

    fn is_gain(&self) -> bool {
        self.points()
            .first()
            .is_some_and(|p| p.get("gain").is_some())
    }
}

#[pymethods]
impl PyFlutterResult {
    /// The dict `flexair flutter --json` prints (sweep, onsets, worst case, verification, p-k).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        guard(py, || json_to_py(py, &self.json))
    }
    /// The text `flexair flutter --json` prints (`indent=None`: one line).
    #[pyo3(signature = (indent = 2))]
    fn to_json(&self, indent: Option<usize>) -> String {
        match indent {
            None => serde_json::to_string(&self.json).unwrap_or_default(),
            Some(2) => serde_json::to_string_pretty(&self.json).unwrap_or_default(),
            Some(n) => {
                let ind = vec![b' '; n];
                let mut out = Vec::new();
                let fmt = serde_json::ser::PrettyFormatter::with_indent(&ind);
                let mut ser = serde_json::Serializer::with_formatter(&mut out, fmt);
                let _ = serde::Serialize::serialize(&self.json, &mut ser);
                String::from_utf8(out).unwrap_or_default()
            }
        }
    }
    /// `ss`, `pk` or `both`.
    #[getter]
    fn method(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "method")
    }
    /// Whether the rigid-body states were held.
    #[getter]
    fn clamped(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "clamped")
    }
    /// `open` or `closed` loop.
    #[getter(r#loop)]
    fn loop_kind(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "loop")
    }
    /// Analysis altitude (m).
    #[getter]
    fn altitude_m(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "altitude_m")
    }
    /// Flutter onset true airspeed (m/s), or None.
    #[getter]
    fn flutter_speed(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "flutter_speed")
    }
    /// Flutter onset Mach number, or None.
    #[getter]
    fn flutter_mach(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "flutter_mach")
    }
    /// Flutter frequency (Hz), or None.
    #[getter]
    fn flutter_frequency_hz(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "flutter_frequency_hz")
    }
    /// The fluttering mode (track name), or None.
    #[getter]
    fn mode(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "mode")
    }
    /// Divergence true airspeed (m/s), or None.
    #[getter]
    fn divergence_speed(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "divergence_speed")
    }
    /// Flutter and divergence gains of a gain sweep (None otherwise or when none).
    #[getter]
    fn flutter_gain(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "flutter_gain")
    }
    /// One sentence: the onsets found (or none in the range) and the configuration.
    #[getter]
    fn message(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "message")
    }
    /// Every onset found (flutter and divergence; list of dicts: kind, mode, track,
    /// parameter, airspeed, mach, qbar, frequency_hz, eigenvalue, bracket, bisections, ...).
    #[getter]
    fn onsets(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "instabilities")
    }
    /// Warnings of the analysis.
    #[getter]
    fn warnings(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "warnings")
    }
    /// Sweep points that could not be trimmed (list of dicts), when not `strict`.
    #[getter]
    fn skipped(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "skipped")
    }
    /// The worst-case search (dict), or None.
    #[getter]
    fn worst_case(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "worst_case")
    }
    /// The verification runs (list of dicts), or None.
    #[getter]
    fn verify(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.get(py, "verify")
    }
    /// The verification logs written.
    #[getter]
    fn logs(&self) -> Vec<String> {
        self.logs.clone()
    }
    /// The p-k result of `method="both"` (a `FlutterResult`), or None.
    #[getter]
    fn pk(&self) -> Option<PyFlutterResult> {
        self.json
            .get("pk")
            .map(|v| PyFlutterResult::from_json(v.clone()))
    }
    /// Tracked mode names (columns of `frequency_hz`, `damping_ratio`, `eigenvalues`).
    #[getter]
    fn mode_names(&self) -> Vec<String> {
        self.points()
            .first()
            .and_then(|p| p.get("modes"))
            .and_then(Value::as_array)
            .map(|m| {
                m.iter()
                    .map(|m| m.get("mode").and_then(Value::as_str).unwrap_or("").into())
                    .collect()
            })
            .unwrap_or_default()
    }
    /// True airspeed of every sweep point (m/s), shape (k,).
    #[getter]
    fn airspeed_m_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.column("airspeed_m_s"))
    }
    /// Mach number of every sweep point, shape (k,).
    #[getter]
    fn mach<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.column("mach"))
    }
    /// Dynamic pressure of every sweep point (Pa), shape (k,).
    #[getter]
    fn qbar_pa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.column("qbar_pa"))
    }
    /// Gain of every point of a gain sweep, shape (k,); None for an airspeed sweep.
    #[getter]
    fn gain<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.is_gain().then(|| array1(py, &self.column("gain")))
    }
    /// Frequency of every tracked mode (Hz), shape (k, n_modes).
    #[getter]
    fn frequency_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (k, n) = (self.points().len(), self.mode_names().len());
        array2(py, self.per_mode("frequency_hz"), k, n)
    }
    /// Damping ratio of every tracked mode, shape (k, n_modes).
    #[getter]
    fn damping_ratio<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (k, n) = (self.points().len(), self.mode_names().len());
        array2(py, self.per_mode("damping_ratio"), k, n)
    }
    /// Eigenvalue of every tracked mode (re in 1/s, im in rad/s), complex, shape (k, n_modes).
    #[getter]
    fn eigenvalues<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Complex64>>> {
        let (k, n) = (self.points().len(), self.mode_names().len());
        let v: Vec<Complex64> = self
            .per_mode("re")
            .into_iter()
            .zip(self.per_mode("im"))
            .map(|(re, im)| Complex64::new(re, im))
            .collect();
        let a = numpy::ndarray::Array2::from_shape_vec((k, n), v).map_err(|e| {
            pyo3::exceptions::PyTypeError::new_err(format!("internal shape error: {e}"))
        })?;
        Ok(numpy::IntoPyArray::into_pyarray(a, py))
    }
    /// The sweep as a long `pandas.DataFrame`, one row per point and tracked mode: `point`,
    /// `airspeed_m_s`, `mach`, `qbar_pa` (`gain` for a gain sweep), `mode`, `frequency_hz`,
    /// `damping_ratio`, `re`, `im`; `df.attrs["units"]` maps every column to its unit (needs
    /// pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            let pd = import_pandas(py, "FlutterResult.to_pandas()")?;
            let names = self.mode_names();
            let gain = self.is_gain();
            let mut cols: Vec<(&str, &str, Bound<'py, PyList>)> =
                vec![("point", "-", PyList::empty(py))];
            for (c, u) in [("airspeed_m_s", "m/s"), ("mach", "-"), ("qbar_pa", "Pa")] {
                cols.push((c, u, PyList::empty(py)));
            }
            if gain {
                cols.push(("gain", "-", PyList::empty(py)));
            }
            for (c, u) in [
                ("mode", ""),
                ("frequency_hz", "Hz"),
                ("damping_ratio", "-"),
                ("re", "1/s"),
                ("im", "rad/s"),
            ] {
                cols.push((c, u, PyList::empty(py)));
            }
            for (i, p) in self.points().iter().enumerate() {
                let modes = p.get("modes").and_then(Value::as_array);
                for j in 0..names.len() {
                    let m = modes.and_then(|m| m.get(j));
                    for (c, _, l) in &cols {
                        match *c {
                            "point" => l.append(i)?,
                            "mode" => l.append(&names[j])?,
                            "frequency_hz" | "damping_ratio" | "re" | "im" => {
                                l.append(Self::number(m.and_then(|m| m.get(*c))))?
                            }
                            _ => l.append(Self::number(p.get(*c)))?,
                        }
                    }
                }
            }
            let data = PyDict::new(py);
            let units = PyDict::new(py);
            for (c, u, l) in cols {
                data.set_item(c, l)?;
                units.set_item(c, u)?;
            }
            let df = pd.getattr("DataFrame")?.call1((data,))?;
            with_units(&df, &units)?;
            Ok(df)
        })
    }
    fn __len__(&self) -> usize {
        self.points().len()
    }
    /// Hash of the report's text (consistent with `==`).
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.json.to_string().hash(&mut h);
        h.finish()
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyFlutterResult>()
            .is_ok_and(|o| *o.get() == *self)
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::pickle::reduce(py, "FlutterResult", &(&self.json, &self.logs))
    }
    fn __repr__(&self) -> String {
        format!(
            "<flexair.FlutterResult: {} points, {}>",
            self.points().len(),
            self.json
                .get("message")
                .and_then(Value::as_str)
                .unwrap_or("")
        )
    }
}

/// `import pandas`, or an `ImportError` naming the method that needs it.
pub fn import_pandas<'py>(py: Python<'py>, method: &str) -> PyResult<Bound<'py, PyModule>> {
    py.import("pandas").map_err(|e| {
        let err = PyImportError::new_err(format!(
            "{method} needs the pandas package (pip install pandas)"
        ));
        err.set_cause(py, Some(e));
        err
    })
}

/// Units on a DataFrame: `df.attrs["units"] = units` (a dict keyed like the columns: `{column:
/// unit}`, or `{group: {name: unit}}` for two-level columns, so that it stays JSON: pandas
/// writes `attrs` into Parquet files and copies them to the columns and frames taken out).
pub fn with_units(df: &Bound<'_, PyAny>, units: &Bound<'_, PyDict>) -> PyResult<()> {
    df.getattr("attrs")?.set_item("units", units)
}

/// Fit the GAFs (as `flexair fit-aero`): returns (fitted aircraft, reports, text).
pub fn fit_aero(
    py: Python<'_>,
    aircraft: &LoadedAircraft,
    lags: Option<usize>,
    out: Option<&Path>,
    protected: Option<&Path>,
    format: Option<&str>,
) -> PyResult<(LoadedAircraft, Value, String)> {
    let format = match (out, format) {
        (_, Some(f)) => Format::from_name(f).ok_or_else(|| {
            invalid(
                py,
                "format",
                format!("expected \"toml\" or \"yaml\", found {f:?}"),
            )
        })?,
        (Some(p), None) => Format::from_path(p).ok_or_else(|| {
            invalid(
                py,
                "out",
                format!(
                    "`{}`: expected a file name ending in .toml, .yaml or .yml",
                    p.display()
                ),
            )
        })?,
        (None, None) => aircraft.source.format,
    };
    if let Some(p) = out {
        let prot: Vec<(&Path, &str)> = protected
            .iter()
            .map(|p| (*p, "the aircraft file"))
            .collect();
        flexair_core::run::check_output("out", p, &prot).py(py)?;
    }
    let file = aircraft.source.file.clone();
    let params: String = aircraft
        .parameters
        .iter()
        .map(|(p, v)| format!(" {p}={v}"))
        .collect();
    py.detach(|| -> Result<_, Error> {
        let (spec, reports) = flexair_core::unsteady_fit::fit_aircraft(&aircraft.source.spec, lags)?;
        let text = flexair_core::unsteady_fit::spec_text(&spec, format)?;
        let header = format!(
            "# Written by flexair.Aircraft.fit_aero (Python) from {file}{}: gaf.unsteady.models fitted to gaf.unsteady.tabulated.\n",
            if params.is_empty() { String::new() } else { format!(" with{params}") }
        );
        let text = format!("{header}{text}");
        let name = out.map(|p| p.display().to_string()).unwrap_or_else(|| format!("{file} (fitted)"));
        let fitted = flexair_core::load_aircraft_str(&name, &text, format)?;
        if let Some(p) = out {
            flexair_core::run::write_atomic(p, text.as_bytes())?;
        }
        Ok((fitted, serde_json::to_value(&reports).unwrap_or_default(), text))
    })
    .py(py)
}
