//! `flexair.Aircraft`: loading, trim, linearization and simulation, each the same core call as
//! the corresponding CLI command (same defaults), with the GIL released.

use crate::convert::{array1, matrix, py_to_json, vector};
use crate::errors::{IntoPyResult, guard, invalid, to_py_err};
use crate::results::{PyLinearModel, PyOperatingPoint, PySimResult, Recorder, SignalNames};
use crate::simulator::PySimulator;
use flexair_core::dynamics::Evaluator;
use flexair_core::integrate::SolverSettings;
use flexair_core::linearize::{linearize, modal_analysis};
use flexair_core::model::{Model, out};
use flexair_core::run::{LogTarget, SimulationJob, Start, TrimTargets};
use flexair_core::sim::scenario::EnvironmentSpec;
use flexair_core::sim::schedule::{parse_cli_signal, spec_from_value};
use flexair_core::sim::{InputSignalSpec, Sample, Simulator};
use flexair_core::spec::AircraftSpec;
use flexair_core::spec::load::Format;
use flexair_core::trim::{OperatingPoint, TrimRequest, TrimSettings, trim};
use flexair_core::{Error, LoadedAircraft};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

/// A failure inside a run: a core error or an exception raised by a Python callable.
#[derive(Debug)]
pub enum Failure {
    Core(Error),
    Py(PyErr),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Core(e)
    }
}

impl flexair_core::run::RunError for Failure {
    fn log_event(&self) -> flexair_core::log::LogEvent {
        use flexair_core::log::LogEvent;
        match self {
            Failure::Core(e) => LogEvent::from_error(e),
            Failure::Py(e) => Python::attach(|py| {
                if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                    LogEvent::interrupted("KeyboardInterrupt").with("code", "interrupted")
                } else {
                    LogEvent::error(format!("Python exception: {e}")).with("code", "python")
                }
            }),
        }
    }
}

impl Failure {
    fn into_py(self, py: Python<'_>) -> PyErr {
        match self {
            Failure::Core(e) => to_py_err(py, e),
            Failure::Py(e) => e,
        }
    }
}

/// An aircraft loaded from a TOML or YAML file (or text, or a dict), validated.
///
/// Construct with `Aircraft.from_file(path)`, `Aircraft.from_str(text, format)` or
/// `Aircraft.from_dict(d)`. Immutable and thread-safe: several threads may trim and simulate
/// the same or different aircraft at once (the GIL is released during the computation).
#[pyclass(frozen, module = "flexair", name = "Aircraft")]
#[derive(Debug)]
pub struct PyAircraft {
    loaded: LoadedAircraft,
    path: Option<PathBuf>,
    /// Names and units of the signals, shared by the results.
    names: Arc<SignalNames>,
}

/// The pickled state of an `Aircraft`: the validated spec (with the parameters set) and the
/// source text, file name and path it was read from (kept for messages and logs; the file is
/// never read again).
#[derive(Debug, Serialize, Deserialize)]
struct AircraftState {
    spec: AircraftSpec,
    parameters: Vec<(String, f64)>,
    file: String,
    source: String,
    format: String,
    path: Option<PathBuf>,
}

impl PyAircraft {
    pub fn new(loaded: LoadedAircraft, path: Option<PathBuf>) -> Self {
        let names = Arc::new(SignalNames::of(&loaded.model));
        Self {
            loaded,
            path,
            names,
        }
    }

    pub fn model(&self) -> &Arc<Model> {
        &self.loaded.model
    }

    /// The aircraft file as named in reports and logs.
    fn file_name(&self) -> String {
        match &self.path {
            Some(path) => path.display().to_string(),
            None => self.loaded.source.file.clone(),
        }
    }

    /// The attachment name of the aircraft in logs.
    fn attachment_name(&self) -> String {
        match &self.path {
            Some(path) => path
                .file_name()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default(),
            None => format!("aircraft.{}", self.format()),
        }
    }

    fn state(&self) -> AircraftState {
        let src = &self.loaded.source;
        AircraftState {
            spec: src.spec.clone(),
            parameters: self.loaded.parameters.clone(),
            file: src.file.clone(),
            source: src.source.clone(),
            format: self.format().into(),
            path: self.path.clone(),
        }
    }

    /// Rebuild a pickled aircraft from its spec: the model is built again (with the same checks
    /// as a file); the source text is parsed only for the positions of later diagnostics.
    pub fn from_pickle(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let s: AircraftState = crate::pickle::loads(py, "Aircraft", data)?;
        let format = Format::from_name(&s.format).unwrap_or(Format::Toml);
        let loaded = py
            .detach(|| -> Result<LoadedAircraft, Error> {
                // Positions without resolving external matrix files (the spec holds their
                // numbers; the files need not exist here).
                let locator = flexair_core::spec::load::locator_of(&s.file, &s.source, format)
                    .unwrap_or_default();
                let source = flexair_core::spec::load::Located {
                    spec: s.spec,
                    locator,
                    file: s.file,
                    source: s.source,
                    format,
                    // Not pickled: the logs of an unpickled aircraft do not attach its
                    // external files (docs/python.md, *Pickling*).
                    external: Default::default(),
                };
                let model = Arc::new(flexair_core::model::build(&source)?);
                Ok(LoadedAircraft {
                    model,
                    source,
                    parameters: s.parameters,
                })
            })
            .py(py)?;
        Ok(Self::new(loaded, s.path))
    }
}

/// The environment of a call (as a scenario file's `[environment]`): `environment` (a dict)
/// when given, else that of an operating point `start` (the one it was trimmed in), else the
/// default (U.S. Standard Atmosphere 1976, standard gravity, calm); its constant wind is
/// `wind_n` (NED, m/s, as `--wind`) when given.
fn environment_spec(
    py: Python<'_>,
    environment: Option<&Bound<'_, PyAny>>,
    wind_n: Option<&Bound<'_, PyAny>>,
    start: Option<&Bound<'_, PyAny>>,
) -> PyResult<EnvironmentSpec> {
    let op = start.and_then(|s| s.cast::<PyOperatingPoint>().ok());
    let mut spec = match crate::convert::environment(py, environment)? {
        Some(s) => s,
        None => op.map(|o| o.get().environment.clone()).unwrap_or_default(),
    };
    if let Some(w) = wind_n {
        let w = vector(py, w, "wind_n", 3, "north, east, down in m/s")?;
        if !w.iter().all(|v| v.is_finite()) {
            return Err(invalid(
                py,
                "wind_n",
                format!("expected finite north, east, down components in m/s, found {w:?}"),
            ));
        }
        spec.wind_n_m_s = [w[0], w[1], w[2]];
    }
    Ok(spec)
}

/// The CS-25 aircraft data of a `cs25={...}` argument (the keys of a scenario gust's `cs25`).
fn cs25_data(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<flexair_core::sim::scenario::Cs25Spec>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let v = py_to_json(py, obj, "cs25")?;
    serde_json::from_value(v).map(Some).map_err(|e| {
        invalid(
            py,
            "cs25",
            format!("expected a dict with z_mo_m, mlw_kg, mtow_kg, mzfw_kg (and optionally vc_eas_m_s, vd_eas_m_s): {e}"),
        )
    })
}

/// An evaluator in the steady part of `spec` (atmosphere, gravity, constant wind).
fn evaluator(py: Python<'_>, model: &Arc<Model>, spec: &EnvironmentSpec) -> PyResult<Evaluator> {
    let mut eval = Evaluator::new(Arc::clone(model));
    eval.env = flexair_core::run::steady_environment(spec).py(py)?;
    Ok(eval)
}

/// Solver settings with optional tolerances (as `--rtol`, `--atol`).
fn solver_settings(rtol: Option<f64>, atol: Option<f64>) -> SolverSettings {
    let mut s = SolverSettings::default();
    if let Some(r) = rtol {
        s.rtol = r;
    }
    if let Some(a) = atol {
        s.atol = a;
    }
    s
}

/// Where a run starts: the file's initial condition (None), an operating point (its state and
/// inputs; its environment is taken by [`environment_spec`]), or a full state vector (with the
/// file's initial inputs).
fn start_of(
    py: Python<'_>,
    model: &Arc<Model>,
    start: Option<&Bound<'_, PyAny>>,
) -> PyResult<Start> {
    let Some(s) = start else {
        return Ok(Start::Initial);
    };
    if let Ok(op) = s.cast::<PyOperatingPoint>() {
        let op = op.get();
        check_same_layout(py, model, &op.model)?;
        return Ok(Start::State {
            x: op.op.x.clone(),
            u: Some(op.op.u.clone()),
        });
    }
    let x = vector(
        py,
        s,
        "start",
        model.n_states(),
        "an OperatingPoint or the full state vector",
    )?;
    Ok(Start::State { x, u: None })
}

/// Initial state and base inputs of a step-by-step simulator (as [`start_of`]).
pub fn start_point(
    py: Python<'_>,
    model: &Arc<Model>,
    eval: &Evaluator,
    start: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    Ok(match start_of(py, model, start)? {
        Start::State { x, u } => (x, u.unwrap_or_else(|| model.initial.inputs.clone())),
        _ => (eval.initial_state(), model.initial.inputs.clone()),
    })
}

/// An operating point of another aircraft is rejected unless it has the same signals.
pub fn check_same_layout(py: Python<'_>, a: &Model, b: &SignalNames) -> PyResult<()> {
    if a.states == b.states && a.inputs == b.inputs && a.outputs == b.outputs {
        Ok(())
    } else {
        Err(invalid(
            py,
            "operating point",
            format!(
                "it belongs to aircraft `{}`, not `{}` (different states or inputs)",
                b.name, a.name
            ),
        ))
    }
}

/// Where the inputs of a run come from besides the base inputs.
enum Inputs {
    /// Signals added to the base inputs (the CLI's `--input`).
    Signals(Vec<InputSignalSpec>),
    /// Absolute inputs per sample, (n_steps + 1) x n_inputs.
    Table(Py<PyAny>),
    /// `u = f(t, y)` called once per step.
    Callable(Py<PyAny>),
}

/// Input signal specs: dicts (keys as `[[inputs]]` of a scenario file) or CLI strings
/// `INPUT:KIND[:key=value,...]`, checked by the core exactly as the CLI's; errors name
/// `inputs[i].FIELD`.
fn signal_specs(py: Python<'_>, items: &[Bound<'_, PyAny>]) -> PyResult<Vec<InputSignalSpec>> {
    let mut specs = Vec::new();
    for (i, item) in items.iter().enumerate() {
        if let Ok(s) = item.cast::<PyString>() {
            specs.push(parse_cli_signal(&s.to_cow()?).py(py)?);
        } else if item.cast::<PyDict>().is_ok() {
            let what = format!("inputs[{i}]");
            let v = py_to_json(py, item, &what)?;
            specs.push(spec_from_value(v, &what).py(py)?);
        } else {
            return Err(invalid(
                py,
                format!("inputs[{i}]"),
                "expected a dict (input, kind, start_s, ...) or a string INPUT:KIND[:key=value,...]",
            ));
        }
    }
    Ok(specs)
}

/// The inputs argument of `simulate`.
fn inputs_of(py: Python<'_>, inputs: Option<&Bound<'_, PyAny>>) -> PyResult<Inputs> {
    let Some(i) = inputs else {
        return Ok(Inputs::Signals(vec![]));
    };
    if i.is_callable() {
        return Ok(Inputs::Callable(i.clone().unbind()));
    }
    if i.cast::<PyDict>().is_ok() || i.cast::<PyString>().is_ok() {
        return Ok(Inputs::Signals(signal_specs(py, std::slice::from_ref(i))?));
    }
    if i.cast::<PyList>().is_ok() || i.cast::<PyTuple>().is_ok() {
        let items: Vec<Bound<'_, PyAny>> = i.try_iter()?.collect::<PyResult<_>>()?;
        if items.is_empty() {
            return Ok(Inputs::Signals(vec![]));
        }
        if items[0].cast::<PyDict>().is_ok() || items[0].cast::<PyString>().is_ok() {
            return Ok(Inputs::Signals(signal_specs(py, &items)?));
        }
    }
    Ok(Inputs::Table(i.clone().unbind()))
}

/// Call `f(t, y)` and write the returned inputs into `u`.
fn call_controller(
    py: Python<'_>,
    f: &Bound<'_, PyAny>,
    model: &Model,
    t: f64,
    y: &[f64],
    u: &mut [f64],
) -> Result<(), Failure> {
    let r = f.call1((t, array1(py, y))).map_err(Failure::Py)?;
    let n = model.n_inputs();
    if let Ok(a) = r.cast::<PyArray1<f64>>()
        && let Ok(ro) = a.try_readonly()
        && let Ok(s) = ro.as_slice()
        && s.len() == n
    {
        u.copy_from_slice(s);
        return Ok(());
    }
    let hint = format!("absolute inputs {}", model.inputs.names().join(", "));
    let v = vector(
        py,
        &r,
        &format!("inputs returned by the callable at t = {t} s"),
        n,
        &hint,
    )
    .map_err(Failure::Py)?;
    u.copy_from_slice(&v);
    Ok(())
}

fn py_repr(obj: Option<&Bound<'_, PyAny>>) -> String {
    match obj {
        None => "None".into(),
        Some(o) => {
            if let Ok(op) = o.cast::<PyOperatingPoint>() {
                return format!("<OperatingPoint {} m/s>", op.get().op.y[out::AIRSPEED]);
            }
            if o.is_callable() {
                return "<callable>".into();
            }
            let r = o.repr().map(|r| r.to_string()).unwrap_or_default();
            if r.len() > 200 {
                format!(
                    "{}...",
                    &r[..r.char_indices().nth(200).map(|c| c.0).unwrap_or(r.len())]
                )
            } else {
                r
            }
        }
    }
}

#[pymethods]
impl PyAircraft {
    /// Load and validate an aircraft file (`.toml`, `.yaml` or `.yml`). Its matrices may be
    /// external files (`{ file = "k.npy" }`) inside its folder; `allow_external_files=True`
    /// accepts files outside it (`..`, absolute paths, symbolic links out).
    ///
    /// Raises `FileError` (an `OSError`) when the file cannot be read and `ConfigError` (with
    /// `file`, `diagnostics`) listing every problem with line, column and field path.
    #[staticmethod]
    #[pyo3(signature = (path, allow_external_files = false))]
    fn from_file(py: Python<'_>, path: PathBuf, allow_external_files: bool) -> PyResult<Self> {
        guard(py, || {
            let opts = flexair_core::spec::external::ExternalOptions::allowing_outside(
                allow_external_files,
            );
            let loaded = py
                .detach(|| flexair_core::load_aircraft_opts(&path, opts))
                .py(py)?;
            Ok(Self::new(loaded, Some(path)))
        })
    }

    /// Load and validate aircraft text in `format` "toml" or "yaml"; `name` is the file name
    /// used in error messages and logs.
    #[staticmethod]
    #[pyo3(signature = (text, format = "toml", name = "<string>"))]
    fn from_str(py: Python<'_>, text: &str, format: &str, name: &str) -> PyResult<Self> {
        guard(py, || {
            let fmt = Format::from_name(format).ok_or_else(|| {
                invalid(
                    py,
                    "format",
                    format!("expected \"toml\" or \"yaml\", found {format:?}"),
                )
            })?;
            let loaded = py
                .detach(|| flexair_core::load_aircraft_str(name, text, fmt))
                .py(py)?;
            Ok(Self::new(loaded, None))
        })
    }

    /// Load and validate an aircraft given as a dict with the file's structure (as parsed from
    /// TOML). It goes straight to the typed spec with the same checks as a file; errors carry
    /// the dict's field paths (`ConfigError.diagnostics[i]["path"]`, no line).
    #[staticmethod]
    #[pyo3(signature = (d, name = "<dict>"))]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>, name: &str) -> PyResult<Self> {
        guard(py, || {
            let value = py_to_json(py, d, "aircraft dict")?;
            let loaded = py
                .detach(|| flexair_core::load_aircraft_value(name, &value))
                .py(py)?;
            Ok(Self::new(loaded, None))
        })
    }

    /// A new aircraft with named parameters set: `changes` maps paths (as `flexair params`
    /// lists them, e.g. `"mass.mass_kg"`, `"modes.wing_bend_1.frequency_hz"`) to numbers. The
    /// same rules apply as to a file: an unknown path raises `InputError` naming the nearest
    /// paths, a value that breaks a rule raises `ConfigError` located at the field's line.
    /// The external matrix files the aircraft was loaded from: dicts with `file` (as the
    /// aircraft file writes it), `path`, `fields`, `size_bytes`, `sha256`, `attached` (whether
    /// a log attaches it). The numbers are in the aircraft; the files are not read again.
    #[getter]
    fn external_files(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let records: Vec<serde_json::Value> = self
            .loaded
            .source
            .external
            .files
            .iter()
            .map(|f| f.record())
            .collect();
        crate::convert::json_to_py(py, &serde_json::Value::Array(records))
    }

    fn with_params(&self, py: Python<'_>, changes: &Bound<'_, PyDict>) -> PyResult<Self> {
        guard(py, || {
            let mut list = Vec::with_capacity(changes.len());
            for (k, v) in changes.iter() {
                let path: String = k.extract().map_err(|_| {
                    invalid(py, "with_params", "keys must be parameter paths (strings)")
                })?;
                let value: f64 = v.extract().map_err(|_| {
                    invalid(py, format!("with_params[{path:?}]"), "expected a number")
                })?;
                list.push((path, value));
            }
            let loaded = &self.loaded;
            let changed = py.detach(|| loaded.with_params(&list)).py(py)?;
            Ok(Self::new(changed, self.path.clone()))
        })
    }

    /// Every numeric field with its path, value and unit, as `flexair params --json` lists
    /// them: a list of dicts with keys `path`, `value`, `unit`.
    fn params(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        guard(py, || crate::convert::to_py(py, &self.loaded.params()))
    }

    /// The named parameters changed since the file was read (`with_params`), in order.
    #[getter]
    fn changed_params(&self) -> Vec<(String, f64)> {
        self.loaded.parameters.clone()
    }

    /// Name from the file's metadata.
    #[getter]
    fn name(&self) -> String {
        self.model().name.clone()
    }
    /// The file name used in messages (the path, `<string>` or `<dict>`).
    #[getter]
    fn file(&self) -> String {
        self.loaded.source.file.clone()
    }
    /// The exact source text (attached to MCAP logs).
    #[getter]
    fn source(&self) -> String {
        self.loaded.source.source.clone()
    }
    /// "toml" or "yaml".
    #[getter]
    fn format(&self) -> &'static str {
        match self.loaded.source.format {
            Format::Toml => "toml",
            Format::Yaml => "yaml",
        }
    }
    /// State names, in state-vector order.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.model().states.names()
    }
    /// State units.
    #[getter]
    fn state_units(&self) -> Vec<String> {
        self.model().states.units()
    }
    /// Input names (surface commands, throttles), in input-vector order.
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.model().inputs.names()
    }
    /// Input units.
    #[getter]
    fn input_units(&self) -> Vec<String> {
        self.model().inputs.units()
    }
    /// Output names (standard flight outputs, then sensors, modal displacements, ...).
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.model().outputs.names()
    }
    /// Output units.
    #[getter]
    fn output_units(&self) -> Vec<String> {
        self.model().outputs.units()
    }
    /// Load names (the `/loads` topic of logs).
    #[getter]
    fn load_names(&self) -> Vec<String> {
        self.model().loads.names()
    }
    /// Load units.
    #[getter]
    fn load_units(&self) -> Vec<String> {
        self.model().loads.units()
    }
    /// Kept elastic modes (dynamic and residualized), file order.
    #[getter]
    fn mode_names(&self) -> Vec<String> {
        self.model()
            .structure
            .modes
            .iter()
            .map(|m| m.name.clone())
            .collect()
    }
    /// Points on the airframe.
    #[getter]
    fn point_names(&self) -> Vec<String> {
        self.model()
            .structure
            .points
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }
    /// The file's initial state (still air).
    #[getter]
    fn initial_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(
            py,
            &Evaluator::new(Arc::clone(self.model())).initial_state(),
        )
    }
    /// The file's initial inputs.
    #[getter]
    fn initial_inputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.model().initial.inputs)
    }

    /// Trim (as `flexair trim`, default settings). Speed (true `airspeed`, `eas` or `mach`) and
    /// `altitude` (geometric, m) default to the file's initial condition; at most one of
    /// `bank_deg`, `turn_rate_deg_s`, `load_factor`, `sideslip_deg` (wings level otherwise).
    ///
    /// `wind_n`: trim in a constant wind (N, E, D) m/s, as `flexair simulate --trim --wind`
    /// does; the operating point keeps it (`op.wind_n`) for `linearize` and `simulate`.
    /// `environment`: a dict with the keys of a scenario file's `[environment]` (atmosphere,
    /// gravity_m_s2, gravity, wind_n_m_s, gusts, turbulence; gusts and turbulence are held at
    /// zero in a trim); the operating point keeps it (`op.environment`).
    ///
    /// Returns an `OperatingPoint`; raises `TrimError` (reason, worst_residual, saturated, log)
    /// when it does not converge and `InputError` for targets out of range or not finite.
    #[pyo3(signature = (airspeed=None, altitude=None, gamma_deg=0.0, bank_deg=None, turn_rate_deg_s=None, load_factor=None, sideslip_deg=None, eas=None, mach=None, heading_deg=0.0, wind_n=None, environment=None))]
    #[allow(clippy::too_many_arguments)]
    fn trim(
        &self,
        py: Python<'_>,
        airspeed: Option<f64>,
        altitude: Option<f64>,
        gamma_deg: f64,
        bank_deg: Option<f64>,
        turn_rate_deg_s: Option<f64>,
        load_factor: Option<f64>,
        sideslip_deg: Option<f64>,
        eas: Option<f64>,
        mach: Option<f64>,
        heading_deg: f64,
        wind_n: Option<&Bound<'_, PyAny>>,
        environment: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyOperatingPoint> {
        guard(py, || {
            let model = Arc::clone(self.model());
            let spec = environment_spec(py, environment, wind_n, None)?;
            let mut eval = evaluator(py, &model, &spec)?;
            let wind = spec.wind_n_m_s;
            let req = TrimTargets {
                airspeed,
                eas,
                mach,
                altitude,
                gamma_deg,
                bank_deg,
                turn_rate_deg_s,
                load_factor,
                sideslip_deg,
                heading_deg,
            }
            .request(&model)
            .py(py)?;
            let op = py
                .detach(|| trim(&mut eval, &req, &TrimSettings::default(), None))
                .py(py)?;
            Ok(PyOperatingPoint {
                model: Arc::clone(&self.names),
                op,
                wind_n: wind,
                environment: spec,
            })
        })
    }

    /// Linearize at an operating point (as `flexair linearize`), in the environment (and wind)
    /// it was trimmed in; `op=None` trims at the file's initial condition first. `environment`
    /// (a dict as a scenario's `[environment]`) replaces the operating point's (or the default,
    /// still air); its gusts and turbulence are held at zero. Returns a `LinearModel` (A, B, C,
    /// D, names, units, modes).
    #[pyo3(signature = (op=None, environment=None))]
    fn linearize(
        &self,
        py: Python<'_>,
        op: Option<&Bound<'_, PyOperatingPoint>>,
        environment: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyLinearModel> {
        guard(py, || {
            let model = Arc::clone(self.model());
            let given: Option<OperatingPoint> = match op {
                Some(o) => {
                    check_same_layout(py, &model, &o.get().model)?;
                    Some(o.get().op.clone())
                }
                None => None,
            };
            let start = op.map(|o| o.as_any().clone());
            let spec = environment_spec(py, environment, None, start.as_ref())?;
            let mut eval = evaluator(py, &model, &spec)?;
            let req = TrimRequest::level(model.initial.airspeed, -model.initial.pos_n.z);
            let (lin, modes) = py
                .detach(|| -> Result<_, Error> {
                    let op = match given {
                        Some(op) => op,
                        None => trim(&mut eval, &req, &TrimSettings::default(), None)?,
                    };
                    let lin = linearize(&mut eval, &op.x, &op.u)?;
                    let modes = modal_analysis(&model, &lin)?;
                    Ok((lin, modes))
                })
                .py(py)?;
            Ok(PyLinearModel { lin, modes })
        })
    }

    /// Simulate (as `flexair simulate`): fixed output interval `dt`, samples every `log_every`
    /// steps and at the end.
    ///
    /// `start`: None (the file's initial condition), an `OperatingPoint` (its state and inputs),
    /// or a full state vector (with the file's initial inputs).
    ///
    /// `inputs`: None (base inputs held); a list of signal dicts in the scenario format
    /// (`input`, `kind`, `start_s`, `duration_s`, `amplitude` | `amplitude_deg`,
    /// `frequency_hz`, `f0_hz`, `f1_hz`, `time_s`, `values`) or CLI strings
    /// `"elevator:doublet:start_s=1,duration_s=2,amplitude_deg=1"`, added to the base inputs;
    /// an array of shape (n_steps + 1, n_inputs) of absolute inputs per step; or a callable
    /// `u(t, y) -> array` (closed loop): called once per step with the outputs y at that
    /// time evaluated with the inputs held so far, it returns the absolute inputs held over the
    /// next step.
    ///
    /// `log`: write an MCAP log there (the same as `flexair simulate --log`). `wind_n`: constant
    /// wind (N, E, D) m/s; by default that of an operating point `start` (`op.wind_n`), else
    /// calm. `rtol`, `atol`: tolerances of adaptive solvers. `environment`: a dict with the keys
    /// of a scenario file's `[environment]` (atmosphere, gravity, wind, gusts, turbulence), as
    /// `flexair simulate --scenario`; by default that of an operating point `start`.
    ///
    /// Work limits (as the CLI's): a run of more than 10^8 steps, a log estimated above 2 GB or
    /// recorded samples estimated above 4 GB of memory raise `InputError` before anything runs,
    /// unless `force=True`.
    ///
    /// Returns a `SimResult`. The GIL is released unless `inputs` is a callable.
    #[pyo3(signature = (start=None, duration=10.0, dt=0.001, solver="rk4", inputs=None, log=None, log_every=1, wind_n=None, rtol=None, atol=None, environment=None, force=false))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        py: Python<'_>,
        start: Option<&Bound<'_, PyAny>>,
        duration: f64,
        dt: f64,
        solver: &str,
        inputs: Option<&Bound<'_, PyAny>>,
        log: Option<PathBuf>,
        log_every: usize,
        wind_n: Option<&Bound<'_, PyAny>>,
        rtol: Option<f64>,
        atol: Option<f64>,
        environment: Option<&Bound<'_, PyAny>>,
        force: bool,
    ) -> PyResult<PySimResult> {
        guard(py, || {
            let model = Arc::clone(self.model());
            let start_at = start_of(py, &model, start)?;
            let spec = environment_spec(py, environment, wind_n, start)?;
            let source = inputs_of(py, inputs)?;
            let log_target = log.as_ref().map(|p| LogTarget {
            path: p.clone(),
            command_line: format!(
                "python: flexair.Aircraft.simulate(start={}, duration={duration}, dt={dt}, solver={solver:?}, inputs={}, log={:?}, log_every={log_every}, wind_n={}, rtol={rtol:?}, atol={atol:?}, environment={}, force={})",
                py_repr(start),
                py_repr(inputs),
                p.display().to_string(),
                py_repr(wind_n),
                py_repr(environment),
                if force { "True" } else { "False" },
            ),
            aircraft_file: self.file_name(),
            attachment_name: self.attachment_name(),
        });
            let job = SimulationJob {
                scenario: flexair_core::sim::scenario::ScenarioSpec {
                    environment: spec,
                    ..Default::default()
                },
                duration: Some(duration),
                dt: Some(dt),
                solver: Some(solver.to_string()),
                rtol,
                atol,
                log_every: Some(log_every),
                inputs: match &source {
                    Inputs::Signals(s) => s.clone(),
                    _ => vec![],
                },
                start: start_at,
                log: log_target,
                force,
                in_memory: true,
                ..Default::default()
            };
            let loaded = &self.loaded;
            let prepared = py
                .detach(|| flexair_core::run::prepare(loaded, &job))
                .py(py)?;
            let n_in = model.n_inputs();
            let table = match &source {
                Inputs::Table(t) => {
                    let rows = prepared.n_steps() as usize + 1;
                    let hint = format!(
                        "n_steps + 1 = {rows} rows, columns {}",
                        model.inputs.names().join(", ")
                    );
                    Some(matrix(py, t.bind(py), "inputs", rows, n_in, &hint)?)
                }
                _ => None,
            };
            let samples = (prepared.n_steps() / prepared.log_every.max(1) as u64).saturating_add(2);
            let mut rec = Recorder::with_capacity(&model, samples.min(1_000_000) as usize);
            // Ctrl-C: Python signal handlers are checked every 1000 samples (the GIL is taken
            // briefly); the log is finished before the exception reaches the caller.
            let mut interrupted: Option<PyErr> = None;
            let mut count = 0u64;
            let mut observe = |s: &Sample| -> Result<(), Failure> {
                rec.push(s)?;
                count += 1;
                if count.is_multiple_of(1000)
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    interrupted = Some(e);
                    return Err(Error::Interrupted { time: s.t }.into());
                }
                Ok(())
            };
            let (solver_name, step) = (prepared.solver.clone(), prepared.dt);
            let result = match (&source, table) {
                (Inputs::Callable(f), _) => {
                    let f = f.bind(py).clone();
                    let m = Arc::clone(&model);
                    let mut callable = |_: u64, sim: &mut Simulator, u: &mut [f64]| {
                        // Outputs at this sample with the inputs held so far, then the new inputs.
                        sim.evaluate_outputs(u)?;
                        call_controller(py, &f, &m, sim.time(), sim.outputs(), u)
                    };
                    prepared.execute(Some(&mut callable), &mut observe, None)
                }
                (_, Some(table)) => py.detach(|| {
                    let mut rows = |k: u64, _: &mut Simulator, u: &mut [f64]| {
                        let k = k as usize;
                        u.copy_from_slice(&table[k * n_in..(k + 1) * n_in]);
                        Ok(())
                    };
                    prepared.execute(Some(&mut rows), &mut observe, None)
                }),
                _ => py.detach(|| prepared.execute(None, &mut observe, None)),
            };
            if let Some(e) = interrupted {
                return Err(e);
            }
            let outcome = result.map_err(|e| e.into_py(py))?;
            PySimResult::new(
                py,
                model,
                rec,
                &outcome.summary,
                solver_name,
                step,
                log.map(|p| p.display().to_string()),
            )
        })
    }

    /// A step-by-step simulator (for co-simulation and custom control loops): see `Simulator`.
    /// `start`, `wind_n` and `environment` as in `simulate` (gusts and turbulence take their
    /// defaults from the start state).
    #[pyo3(signature = (start=None, dt=0.001, solver="rk4", wind_n=None, rtol=None, atol=None, environment=None))]
    fn simulator(
        &self,
        py: Python<'_>,
        start: Option<&Bound<'_, PyAny>>,
        dt: f64,
        solver: &str,
        wind_n: Option<&Bound<'_, PyAny>>,
        rtol: Option<f64>,
        atol: Option<f64>,
        environment: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PySimulator> {
        guard(py, || {
            let model = Arc::clone(self.model());
            let spec = environment_spec(py, environment, wind_n, start)?;
            let mut eval = evaluator(py, &model, &spec)?;
            let (x0, base) = start_point(py, &model, &eval, start)?;
            if spec.has_field() && x0.len() == model.n_states() {
                let at =
                    flexair_core::sim::environment::Start::of_state(&model, &eval.env.wind_n, &x0);
                eval.env = flexair_core::sim::environment::build(&spec, &at).py(py)?;
            }
            let sim = Simulator::new(eval, x0, dt, solver, &solver_settings(rtol, atol)).py(py)?;
            PySimulator::new(py, sim, base)
        })
    }

    /// A family of 1 - cosine gusts from a trim (as `flexair gust`, docs/load-cases.md):
    /// `gradients` (m, default 10 from 9 to 107), the amplitude `amplitude_m_s` (TAS) or
    /// `design="cs25"` with `cs25={"z_mo_m", "mlw_kg", "mtow_kg", "mzfw_kg"[, "vc_eas_m_s",
    /// "vd_eas_m_s"]}`, up and down (or, `lateral=True`, right and left). Returns the dict of
    /// `flexair gust --json`: `stations`, `nz`, `cases`.
    #[pyo3(signature = (airspeed=None, altitude=None, eas=None, mach=None, gradients=None, amplitude_m_s=None, design=None, cs25=None, lateral=false, duration=10.0, dt=0.001, solver="rk4", start=0.0, threads=0, environment=None, wind_n=None))]
    #[allow(clippy::too_many_arguments)]
    fn gust(
        &self,
        py: Python<'_>,
        airspeed: Option<f64>,
        altitude: Option<f64>,
        eas: Option<f64>,
        mach: Option<f64>,
        gradients: Option<Vec<f64>>,
        amplitude_m_s: Option<f64>,
        design: Option<&str>,
        cs25: Option<&Bound<'_, PyAny>>,
        lateral: bool,
        duration: f64,
        dt: f64,
        solver: &str,
        start: f64,
        threads: usize,
        environment: Option<&Bound<'_, PyAny>>,
        wind_n: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        use flexair_core::gust_family::{self, FamilyDirection, GustAmplitude, GustFamily};
        guard(py, || {
            let model = Arc::clone(self.model());
            let spec = environment_spec(py, environment, wind_n, None)?;
            let amplitude = match (design, amplitude_m_s) {
                (Some("cs25"), None) => GustAmplitude::Cs25(cs25_data(py, cs25)?.ok_or_else(|| {
                    invalid(py, "cs25", "design=\"cs25\" needs cs25={\"z_mo_m\", \"mlw_kg\", \"mtow_kg\", \"mzfw_kg\"}")
                })?),
                (None, Some(u)) => GustAmplitude::Given(u),
                (Some(d), None) => {
                    return Err(invalid(py, "design", format!("expected \"cs25\", found {d:?}")));
                }
                _ => {
                    return Err(invalid(
                        py,
                        "amplitude_m_s",
                        "give amplitude_m_s or design=\"cs25\" (with cs25={...}), not both",
                    ));
                }
            };
            let mut fam = GustFamily::new(
                gradients.unwrap_or_else(|| GustFamily::gradients(9.0, 107.0, 10)),
                amplitude,
            );
            fam.direction = if lateral {
                FamilyDirection::Lateral
            } else {
                FamilyDirection::Vertical
            };
            fam.duration_s = duration;
            fam.dt_s = dt;
            fam.solver = solver.to_string();
            fam.start_s = start;
            fam.threads = threads;
            let targets = TrimTargets {
                airspeed,
                eas,
                mach,
                altitude,
                ..TrimTargets::default()
            };
            let r = py
                .detach(|| gust_family::trim_and_run(&model, &spec, &targets, &fam))
                .py(py)?;
            crate::convert::json_to_py(py, &gust_family::to_json(&r))
        })
    }

    /// Continuous-turbulence loads from the linear model at a trim (as `flexair turbulence`,
    /// docs/load-cases.md): `frequencies=(start_hz, stop_hz, n)` (logarithmic), U_sigma by
    /// CS 25.341(b) (with `cs25={...}` for F_g and the V_C-V_D factor) or `u_sigma_m_s`,
    /// vertical or `lateral=True`. Returns the dict of `flexair turbulence --json`.
    #[pyo3(signature = (airspeed=None, altitude=None, eas=None, mach=None, frequencies=(0.01, 20.0, 1000), u_sigma_m_s=None, cs25=None, lateral=false, scale_length_m=762.0, environment=None, wind_n=None))]
    #[allow(clippy::too_many_arguments)]
    fn turbulence(
        &self,
        py: Python<'_>,
        airspeed: Option<f64>,
        altitude: Option<f64>,
        eas: Option<f64>,
        mach: Option<f64>,
        frequencies: (f64, f64, usize),
        u_sigma_m_s: Option<f64>,
        cs25: Option<&Bound<'_, PyAny>>,
        lateral: bool,
        scale_length_m: f64,
        environment: Option<&Bound<'_, PyAny>>,
        wind_n: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        use flexair_core::turbulence_loads::{self, FrequencyGrid, Intensity, TurbulenceJob};
        guard(py, || {
            let model = Arc::clone(self.model());
            let spec = environment_spec(py, environment, wind_n, None)?;
            let intensity = match (u_sigma_m_s, cs25_data(py, cs25)?) {
                (Some(u), None) => Intensity::Given(u),
                (None, c) => Intensity::Cs25(c),
                (Some(_), Some(_)) => {
                    return Err(invalid(
                        py,
                        "u_sigma_m_s",
                        "give u_sigma_m_s or cs25, not both",
                    ));
                }
            };
            let job = TurbulenceJob {
                lateral,
                grid: FrequencyGrid {
                    start_hz: frequencies.0,
                    stop_hz: frequencies.1,
                    n: frequencies.2,
                },
                scale_length_m,
                intensity,
                ..TurbulenceJob::default()
            };
            let targets = TrimTargets {
                airspeed,
                eas,
                mach,
                altitude,
                ..TrimTargets::default()
            };
            let r = py
                .detach(|| turbulence_loads::trim_and_run(&model, &spec, &targets, &job))
                .py(py)?;
            crate::convert::json_to_py(py, &turbulence_loads::to_json(&r))
        })
    }

    /// Flutter and aeroservoelastic stability sweep (as `flexair flutter`, docs/flutter.md;
    /// every flag is a keyword): `speeds` (true airspeeds, m/s) or `mach`, each a string
    /// `"START:STOP:STEP"` as the flag, one number or a sequence; `altitude` (m); `clamped`;
    /// `open_loop`; `method` "ss", "pk" or "both"; `gain_sweep` (values as `speeds`) of the
    /// control law `law` at a single speed; `worst_case` (a list of
    /// `"mode:NAME:frequency_hz=LO:HI"`-style ranges); `verify` (nonlinear runs at 0.97 and
    /// 1.03 x the onset, logs `verify_prefix`-below/above.mcap, step `verify_dt`);
    /// `tolerance`; `threads` (0: all cores); `eigensolver` "auto", "dense" or "decoupled";
    /// `strict`; `plot` and `root_locus` (.svg files). `environment` (a dict as a scenario's
    /// `[environment]`) and `wind_n` replace `--scenario`.
    ///
    /// Returns a `FlutterResult` whose `to_dict()` is the `flexair flutter --json` report.
    #[pyo3(signature = (altitude, speeds=None, mach=None, clamped=false, open_loop=false, method="ss", gain_sweep=None, law=None, worst_case=None, verify=false, verify_prefix="flutter-verify", verify_dt=1e-3, tolerance=flexair_core::flutter::DEFAULT_TOLERANCE, threads=0, eigensolver="auto", strict=false, plot=None, root_locus=None, environment=None, wind_n=None))]
    #[allow(clippy::too_many_arguments)]
    fn flutter(
        &self,
        py: Python<'_>,
        altitude: f64,
        speeds: Option<&Bound<'_, PyAny>>,
        mach: Option<&Bound<'_, PyAny>>,
        clamped: bool,
        open_loop: bool,
        method: &str,
        gain_sweep: Option<&Bound<'_, PyAny>>,
        law: Option<String>,
        worst_case: Option<Vec<String>>,
        verify: bool,
        verify_prefix: &str,
        verify_dt: f64,
        tolerance: f64,
        threads: usize,
        eigensolver: &str,
        strict: bool,
        plot: Option<PathBuf>,
        root_locus: Option<PathBuf>,
        environment: Option<&Bound<'_, PyAny>>,
        wind_n: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<crate::flutter::PyFlutterResult> {
        use crate::flutter::range_arg;
        guard(py, || {
            let opt = |o: Option<&Bound<'_, PyAny>>, what: &str| -> PyResult<Option<Vec<f64>>> {
                o.filter(|o| !o.is_none())
                    .map(|o| range_arg(py, o, what))
                    .transpose()
            };
            let args = crate::flutter::FlutterArgs {
                altitude,
                speeds: opt(speeds, "speeds")?,
                mach: opt(mach, "mach")?,
                clamped,
                open_loop,
                method: method.into(),
                gain_sweep: opt(gain_sweep, "gain_sweep")?,
                law,
                worst_case: worst_case.unwrap_or_default(),
                verify,
                verify_prefix: verify_prefix.into(),
                verify_dt,
                tolerance,
                threads,
                eigensolver: eigensolver.into(),
                strict,
                plot,
                root_locus,
                environment: environment_spec(py, environment, wind_n, None)?,
                file: self.file_name(),
                path: self.path.clone(),
                attachment_name: self.attachment_name(),
                command_line: format!(
                    "python: flexair.Aircraft.flutter(altitude={altitude}, speeds={}, mach={}, method={method:?}, ...)",
                    py_repr(speeds),
                    py_repr(mach)
                ),
            };
            crate::flutter::flutter(py, &self.loaded, &args)
        })
    }

    /// Fit rational function approximations to the tabulated GAFs (as `flexair fit-aero`):
    /// `lags` overrides `gaf.unsteady.fit.lags`. `out`: also write the fitted aircraft file
    /// there (.toml, .yaml or .yml; never the aircraft's own file); `format` "toml" or "yaml"
    /// of the text (default: by `out`'s extension, else this aircraft's format).
    ///
    /// Returns a dict: `reports` (one per Mach node, as `flexair fit-aero --json`: mach,
    /// entry_max_rel, max_rel, rms_rel), `models` (the fitted `gaf.unsteady.models`),
    /// `aircraft` (the fitted `Aircraft`), `text` (the fitted file's text) and `out`.
    #[pyo3(signature = (lags=None, out=None, format=None))]
    fn fit_aero(
        &self,
        py: Python<'_>,
        lags: Option<usize>,
        out: Option<PathBuf>,
        format: Option<&str>,
    ) -> PyResult<Py<PyAny>> {
        guard(py, || {
            let (fitted, reports, text) = crate::flutter::fit_aero(
                py,
                &self.loaded,
                lags,
                out.as_deref(),
                self.path.as_deref(),
                format,
            )?;
            let models = fitted
                .source
                .spec
                .gaf
                .as_ref()
                .and_then(|g| g.unsteady.as_ref())
                .map(|u| serde_json::to_value(&u.models).unwrap_or_default())
                .unwrap_or_default();
            let d = PyDict::new(py);
            d.set_item("reports", crate::convert::json_to_py(py, &reports)?)?;
            d.set_item("models", crate::convert::json_to_py(py, &models)?)?;
            d.set_item("aircraft", Self::new(fitted, out.clone()))?;
            d.set_item("text", text)?;
            d.set_item("out", out.map(|p| p.display().to_string()))?;
            Ok(d.into_any().unbind())
        })
    }

    /// Pickles as the validated spec with its parameters and source text (not a file path):
    /// it unpickles where the file does not exist.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::pickle::reduce(py, "Aircraft", &self.state())
    }

    /// Hash of the source text, file name and parameters (consistent with `==`).
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let src = &self.loaded.source;
        (&src.source, &src.file).hash(&mut h);
        for (p, v) in &self.loaded.parameters {
            (p, v.to_bits()).hash(&mut h);
        }
        h.finish()
    }

    /// Equal aircraft have the same spec, parameters, source text and file name.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyAircraft>().is_ok_and(|o| {
            let (a, b) = (&o.get().loaded, &self.loaded);
            a.source.spec == b.source.spec
                && a.parameters == b.parameters
                && a.source.source == b.source.source
                && a.source.file == b.source.file
                && a.source.format == b.source.format
        })
    }

    fn __repr__(&self) -> String {
        let m = self.model();
        format!(
            "<flexair.Aircraft {:?} from {}: {} states, {} inputs, {} outputs>",
            m.name,
            self.loaded.source.file,
            m.n_states(),
            m.n_inputs(),
            m.n_outputs()
        )
    }
}
