//! Result objects: `OperatingPoint`, `LinearModel`, `SimResult` (read-only views of core
//! results). Each pickles as its own state ([`crate::pickle`]): the results keep the names and
//! units of the aircraft's signals ([`SignalNames`]), not the aircraft.

use crate::convert::{array1, array2, named, to_py};
use crate::errors::guard;
use flexair_core::linearize::{LinearModel, ModeInfo};
use flexair_core::model::{Model, Signals};
use flexair_core::sim::scenario::EnvironmentSpec;
use flexair_core::trim::OperatingPoint;
use numpy::{Complex64, PyArray1, PyArray2};
use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The names and units of an aircraft's signals (what the results need of the model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalNames {
    /// The aircraft's name.
    pub name: String,
    pub states: Signals,
    pub inputs: Signals,
    pub outputs: Signals,
    pub loads: Signals,
}

impl SignalNames {
    pub fn of(m: &Model) -> Self {
        Self {
            name: m.name.clone(),
            states: m.states.clone(),
            inputs: m.inputs.clone(),
            outputs: m.outputs.clone(),
            loads: m.loads.clone(),
        }
    }
}

/// A converged trim: states, inputs and outputs at equilibrium.
///
/// Returned by `Aircraft.trim`; pass it to `Aircraft.linearize`, `Aircraft.simulate(start=op)`
/// or `Aircraft.simulator(start=op)`.
#[pyclass(frozen, module = "flexair", name = "OperatingPoint")]
#[derive(Debug, Clone)]
pub struct PyOperatingPoint {
    pub model: Arc<SignalNames>,
    pub op: OperatingPoint,
    /// Wind (NED, m/s) the point was trimmed in.
    pub wind_n: [f64; 3],
    /// The environment the point was trimmed in (its constant wind is `wind_n`).
    pub environment: EnvironmentSpec,
}

/// The pickled state of an `OperatingPoint`.
#[derive(Debug, Serialize, Deserialize)]
struct OpState {
    names: SignalNames,
    op: OperatingPoint,
    wind_n: [f64; 3],
    environment: EnvironmentSpec,
}

impl PartialEq for PyOperatingPoint {
    fn eq(&self, o: &Self) -> bool {
        *self.model == *o.model
            && self.op == o.op
            && self.wind_n == o.wind_n
            && self.environment == o.environment
    }
}

impl PyOperatingPoint {
    pub fn from_pickle(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let s: OpState = crate::pickle::loads(py, "OperatingPoint", data)?;
        Ok(Self {
            model: Arc::new(s.names),
            op: s.op,
            wind_n: s.wind_n,
            environment: s.environment,
        })
    }
}

fn saturated<'py>(py: Python<'py>, op: &OperatingPoint) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for (n, v) in &op.saturated {
        let d = PyDict::new(py);
        d.set_item("input", n)?;
        d.set_item("value", v)?;
        l.append(d)?;
    }
    Ok(l)
}

#[pymethods]
impl PyOperatingPoint {
    /// State values by name (full state: NED position, quaternion, body velocity, ...).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || named(py, &self.model.states, &self.op.x))
    }
    /// Input values by name (surface commands in rad, throttles 0..1).
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || named(py, &self.model.inputs, &self.op.u))
    }
    /// Output values by name.
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || named(py, &self.model.outputs, &self.op.y))
    }
    /// Full state vector (order of `Aircraft.state_names`).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.op.x)
    }
    /// Input vector (order of `Aircraft.input_names`).
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.op.u)
    }
    /// Output vector (order of `Aircraft.output_names`).
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.op.y)
    }
    /// State derivative at the point (position and attitude move; the rest vanishes).
    #[getter]
    fn dx<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.op.dx)
    }
    /// max |scaled residual| at the solution.
    #[getter]
    fn residual_norm(&self) -> f64 {
        self.op.residual_norm
    }
    /// Levenberg-Marquardt iterations used.
    #[getter]
    fn iterations(&self) -> usize {
        self.op.iterations
    }
    /// Wind (north, east, down; m/s) the point was trimmed in; `simulate(start=op)` and
    /// `linearize(op)` use it.
    #[getter]
    fn wind_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.wind_n)
    }
    /// The environment the point was trimmed in, as a dict with the keys of a scenario file's
    /// `[environment]` (atmosphere, gravity, wind, gusts, turbulence); `linearize(op)` and
    /// `simulate(start=op)` use it unless given another.
    #[getter]
    fn environment(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.environment)
    }
    /// Always True (a failed trim raises `TrimError`).
    #[getter]
    fn converged(&self) -> bool {
        true
    }
    /// Per-iteration log: list of dicts (iteration, residual_norm, worst_residual, step_norm,
    /// lambda, qp, active_bounds).
    #[getter]
    fn log(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        guard(py, || to_py(py, &self.op.log))
    }
    /// Inputs on a limit at the solution: list of dicts {"input", "value"}.
    #[getter]
    fn saturated<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        guard(py, || saturated(py, &self.op))
    }
    /// The same dict as `flexair trim --json` prints.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let d = PyDict::new(py);
            d.set_item("converged", true)?;
            d.set_item("iterations", self.op.iterations)?;
            d.set_item("residual_norm", self.op.residual_norm)?;
            d.set_item("states", self.states(py)?)?;
            d.set_item("inputs", self.inputs(py)?)?;
            d.set_item("outputs", self.outputs(py)?)?;
            d.set_item("saturated", saturated(py, &self.op)?)?;
            d.set_item("log", self.log(py)?)?;
            Ok(d)
        })
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let state = OpState {
            names: (*self.model).clone(),
            op: self.op.clone(),
            wind_n: self.wind_n,
            environment: self.environment.clone(),
        };
        crate::pickle::reduce(py, "OperatingPoint", &state)
    }
    /// Hash of the state vector (consistent with `==`).
    fn __hash__(&self) -> u64 {
        crate::pickle::hash_bits(&self.op.x)
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyOperatingPoint>()
            .is_ok_and(|o| *o.get() == *self)
    }
    fn __repr__(&self) -> String {
        use flexair_core::model::out;
        let y = &self.op.y;
        format!(
            "<flexair.OperatingPoint {}: airspeed {:.3} m/s, altitude {:.1} m, alpha {:.4} deg, theta {:.4} deg, {} iterations, residual {:.1e}>",
            self.model.name,
            y[out::AIRSPEED],
            y[out::ALTITUDE],
            y[out::ALPHA].to_degrees(),
            y[out::THETA].to_degrees(),
            self.op.iterations,
            self.op.residual_norm
        )
    }
}

/// A named linear state-space model dx = A x + B u, y = C x + D u (deviations from the
/// operating point; Euler angles in place of the quaternion), with its modes.
#[pyclass(frozen, module = "flexair", name = "LinearModel")]
#[derive(Debug)]
pub struct PyLinearModel {
    pub lin: LinearModel,
    pub modes: Vec<ModeInfo>,
}

/// The pickled state of a `LinearModel`: every field (the core's serde form of a linear model
/// leaves the disturbance part out).
#[derive(Debug, Serialize, Deserialize)]
struct LinearState {
    lin: LinearModel,
    disturbances: Signals,
    disturbance_roles: Vec<flexair_core::model::DisturbanceRole>,
    b_w: Vec<f64>,
    d_w: Vec<f64>,
    disturbance_x_m: Vec<f64>,
    disturbance_delay_s: Vec<f64>,
    modes: Vec<ModeInfo>,
}

impl PyLinearModel {
    fn state_bytes(&self) -> Result<Vec<u8>, String> {
        let l = &self.lin;
        crate::pickle::dumps(&LinearState {
            lin: l.clone(),
            disturbances: l.disturbances.clone(),
            disturbance_roles: l.layout.disturbances.clone(),
            b_w: l.b_w.clone(),
            d_w: l.d_w.clone(),
            disturbance_x_m: l.disturbance_x_m.clone(),
            disturbance_delay_s: l.disturbance_delay_s.clone(),
            modes: self.modes.clone(),
        })
    }
    pub fn from_pickle(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let s: LinearState = crate::pickle::loads(py, "LinearModel", data)?;
        let mut lin = s.lin;
        lin.disturbances = s.disturbances;
        lin.layout.disturbances = s.disturbance_roles;
        lin.b_w = s.b_w;
        lin.d_w = s.d_w;
        lin.disturbance_x_m = s.disturbance_x_m;
        lin.disturbance_delay_s = s.disturbance_delay_s;
        Ok(Self {
            lin,
            modes: s.modes,
        })
    }
}

#[pymethods]
impl PyLinearModel {
    /// State matrix, shape (n, n).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            array2(py, self.lin.a.clone(), self.lin.n(), self.lin.n())
        })
    }
    /// Input matrix, shape (n, m).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            array2(py, self.lin.b.clone(), self.lin.n(), self.lin.m())
        })
    }
    /// Output matrix, shape (p, n).
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            array2(py, self.lin.c.clone(), self.lin.p(), self.lin.n())
        })
    }
    /// Feedthrough matrix, shape (p, m).
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            array2(py, self.lin.d.clone(), self.lin.p(), self.lin.m())
        })
    }
    /// Disturbance input matrix d(dx)/dw, shape (n, n_w): the gust velocities at the zones
    /// without their delays (`disturbance_names`, m/s).
    #[getter(B_w)]
    fn b_w<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            array2(py, self.lin.b_w.clone(), self.lin.n(), self.lin.n_w())
        })
    }
    /// Disturbance feedthrough dy/dw, shape (p, n_w).
    #[getter(D_w)]
    fn d_w<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            array2(py, self.lin.d_w.clone(), self.lin.p(), self.lin.n_w())
        })
    }
    /// Disturbance input names (`gust_u`, `gust_v.ZONE`, `gust_w.ZONE`; without zones
    /// `gust_u`, `gust_v`, `gust_w` at the CG).
    #[getter]
    fn disturbance_names(&self) -> Vec<String> {
        self.lin.disturbances.names()
    }
    /// Disturbance input units.
    #[getter]
    fn disturbance_units(&self) -> Vec<String> {
        self.lin.disturbances.units()
    }
    /// Body x (m, forward) of every disturbance's zone relative to the CG, the reference x of
    /// the penetration delays.
    #[getter]
    fn disturbance_x_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.lin.disturbance_x_m)
    }
    /// Penetration delay -x / V0 (s) of every disturbance column at the operating airspeed:
    /// a frequency response multiplies column j by exp(-i omega delay_j).
    #[getter]
    fn disturbance_delay_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.lin.disturbance_delay_s)
    }
    /// Operating point in the linear model's state coordinates.
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.lin.x0)
    }
    /// Operating inputs.
    #[getter]
    fn u0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.lin.u0)
    }
    /// Operating outputs.
    #[getter]
    fn y0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.lin.y0)
    }
    /// State names of the linear model (Euler angles phi, theta, psi replace the quaternion).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.lin.states.names()
    }
    /// State units.
    #[getter]
    fn state_units(&self) -> Vec<String> {
        self.lin.states.units()
    }
    /// Input names.
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.lin.inputs.names()
    }
    /// Input units.
    #[getter]
    fn input_units(&self) -> Vec<String> {
        self.lin.inputs.units()
    }
    /// Output names.
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.lin.outputs.names()
    }
    /// Output units.
    #[getter]
    fn output_units(&self) -> Vec<String> {
        self.lin.outputs.units()
    }
    /// Eigenvalues with interpretation: list of dicts (re, im, frequency_hz, damping_ratio,
    /// time_to_half_s, time_to_double_s, mode), as `flexair linearize --json` "eigenvalues".
    #[getter]
    fn modes(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        guard(py, || to_py(py, &self.modes))
    }
    /// Eigenvalues of A as a complex array (order of `modes`).
    #[getter]
    fn eigenvalues<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        let v: Vec<Complex64> = self
            .modes
            .iter()
            .map(|m| Complex64::new(m.re, m.im))
            .collect();
        PyArray1::from_vec(py, v)
    }
    /// A `control.StateSpace` with the signal names, '.' replaced by '_' (python-control does
    /// not allow dots: `nose_gyro.q` becomes `nose_gyro_q`). Needs the python-control package.
    fn to_control<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            let control = py.import("control").map_err(|e| {
                let err = PyImportError::new_err(
                    "LinearModel.to_control() needs the python-control package (pip install control)",
                );
                err.set_cause(py, Some(e));
                err
            })?;
            // python-control does not allow '.' in signal names.
            let names = |s: &Signals| -> Vec<String> {
                s.signals.iter().map(|x| x.name.replace('.', "_")).collect()
            };
            let kw = PyDict::new(py);
            kw.set_item("states", names(&self.lin.states))?;
            kw.set_item("inputs", names(&self.lin.inputs))?;
            kw.set_item("outputs", names(&self.lin.outputs))?;
            control.getattr("ss")?.call(
                (self.a(py)?, self.b(py)?, self.c(py)?, self.d(py)?),
                Some(&kw),
            )
        })
    }
    /// The same dict as `flexair linearize --json` prints, without its "trim" entry.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let d = PyDict::new(py);
            d.set_item("state_names", self.state_names())?;
            d.set_item("state_units", self.state_units())?;
            d.set_item("input_names", self.input_names())?;
            d.set_item("input_units", self.input_units())?;
            d.set_item("output_names", self.output_names())?;
            d.set_item("output_units", self.output_units())?;
            d.set_item("A", self.a(py)?.call_method0("tolist")?)?;
            d.set_item("B", self.b(py)?.call_method0("tolist")?)?;
            d.set_item("C", self.c(py)?.call_method0("tolist")?)?;
            d.set_item("D", self.d(py)?.call_method0("tolist")?)?;
            d.set_item("x0", &self.lin.x0)?;
            d.set_item("u0", &self.lin.u0)?;
            d.set_item("y0", &self.lin.y0)?;
            d.set_item("eigenvalues", self.modes(py)?)?;
            Ok(d)
        })
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let data = self.state_bytes().map_err(|e| {
            crate::errors::flexair_error(py, format!("cannot pickle flexair.LinearModel: {e}"))
        })?;
        crate::pickle::reduce_bytes(py, "LinearModel", &data)
    }
    /// Hash of A (consistent with `==`).
    fn __hash__(&self) -> u64 {
        crate::pickle::hash_bits(&self.lin.a)
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyLinearModel>().is_ok_and(|o| {
            let (a, b) = (o.get().state_bytes(), self.state_bytes());
            a.is_ok() && a == b
        })
    }
    fn __repr__(&self) -> String {
        format!(
            "<flexair.LinearModel: {} states, {} inputs, {} outputs>",
            self.lin.n(),
            self.lin.m(),
            self.lin.p()
        )
    }
}

/// Sampled time histories recorded during a run (row-major, one row per sample).
#[derive(Debug, Default)]
pub struct Recorder {
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub loads: Vec<f64>,
}

impl Recorder {
    /// Room for `n` samples of `m`.
    pub fn with_capacity(m: &Model, n: usize) -> Self {
        Self {
            t: Vec::with_capacity(n),
            x: Vec::with_capacity(n * m.n_states()),
            y: Vec::with_capacity(n * m.n_outputs()),
            u: Vec::with_capacity(n * m.n_inputs()),
            loads: Vec::with_capacity(n * m.loads.len()),
        }
    }
    /// Append one sample.
    /// Append one sample; running out of memory is an error, not an abort.
    pub fn push(&mut self, s: &flexair_core::sim::Sample) -> Result<(), flexair_core::Error> {
        let recorded = self.t.len();
        let full = |_| {
            flexair_core::Error::invalid(
                "simulate",
                format!(
                    "out of memory after recording {} samples (t = {} s); sample less often (log_every) or shorten the run",
                    recorded, s.t
                ),
            )
        };
        self.t.try_reserve(1).map_err(full)?;
        self.x.try_reserve(s.x.len()).map_err(full)?;
        self.y.try_reserve(s.y.len()).map_err(full)?;
        self.u.try_reserve(s.u.len()).map_err(full)?;
        self.loads.try_reserve(s.loads.len()).map_err(full)?;
        self.t.push(s.t);
        self.x.extend_from_slice(s.x);
        self.y.extend_from_slice(s.y);
        self.u.extend_from_slice(s.u);
        self.loads.extend_from_slice(s.loads);
        Ok(())
    }
}

/// The result of `Aircraft.simulate`: sampled time histories (rows = samples).
#[pyclass(frozen, module = "flexair", name = "SimResult")]
#[derive(Debug)]
pub struct PySimResult {
    /// Sample times (s), shape (k,).
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// States, shape (k, n_states).
    #[pyo3(get)]
    states: Py<PyArray2<f64>>,
    /// Outputs, shape (k, n_outputs).
    #[pyo3(get)]
    outputs: Py<PyArray2<f64>>,
    /// Inputs held from each sample time, shape (k, n_inputs).
    #[pyo3(get)]
    inputs: Py<PyArray2<f64>>,
    /// Loads (the `/loads` log topic), shape (k, n_loads).
    #[pyo3(get)]
    loads: Py<PyArray2<f64>>,
    /// Integrator name.
    #[pyo3(get)]
    solver: String,
    /// Step (s).
    #[pyo3(get)]
    dt: f64,
    /// MCAP log written, or None.
    #[pyo3(get)]
    log: Option<String>,
    model: Arc<SignalNames>,
    summary: serde_json::Value,
    final_x: Vec<f64>,
    final_y: Vec<f64>,
}

/// The pickled state of a `SimResult`.
#[derive(Debug, Serialize, Deserialize)]
struct SimState {
    names: SignalNames,
    t: Vec<f64>,
    states: Vec<f64>,
    outputs: Vec<f64>,
    inputs: Vec<f64>,
    loads: Vec<f64>,
    solver: String,
    dt: f64,
    log: Option<String>,
    summary: serde_json::Value,
    final_x: Vec<f64>,
    final_y: Vec<f64>,
}

/// The values of an array, in C order.
fn values<D: numpy::ndarray::Dimension>(a: &Bound<'_, numpy::PyArray<f64, D>>) -> Vec<f64> {
    use numpy::PyArrayMethods;
    let ro = a.readonly();
    ro.as_slice()
        .map(|s| s.to_vec())
        .unwrap_or_else(|_| ro.as_array().iter().copied().collect())
}

impl PySimResult {
    pub fn new(
        py: Python<'_>,
        model: Arc<Model>,
        rec: Recorder,
        summary: &flexair_core::sim::RunSummary,
        solver: String,
        dt: f64,
        log: Option<String>,
    ) -> PyResult<Self> {
        let k = rec.t.len();
        let (n, m, p, l) = (
            model.n_states(),
            model.n_inputs(),
            model.n_outputs(),
            model.loads.len(),
        );
        let model = Arc::new(SignalNames::of(&model));
        let final_x = rec.x[rec.x.len().saturating_sub(n)..].to_vec();
        let final_y = rec.y[rec.y.len().saturating_sub(p)..].to_vec();
        Ok(Self {
            t: PyArray1::from_vec(py, rec.t).unbind(),
            states: array2(py, rec.x, k, n)?.unbind(),
            outputs: array2(py, rec.y, k, p)?.unbind(),
            inputs: array2(py, rec.u, k, m)?.unbind(),
            loads: array2(py, rec.loads, k, l)?.unbind(),
            solver,
            dt,
            log,
            summary: serde_json::to_value(summary).unwrap_or_default(),
            model,
            final_x,
            final_y,
        })
    }

    fn state_bytes(&self, py: Python<'_>) -> Result<Vec<u8>, String> {
        crate::pickle::dumps(&SimState {
            names: (*self.model).clone(),
            t: values(self.t.bind(py)),
            states: values(self.states.bind(py)),
            outputs: values(self.outputs.bind(py)),
            inputs: values(self.inputs.bind(py)),
            loads: values(self.loads.bind(py)),
            solver: self.solver.clone(),
            dt: self.dt,
            log: self.log.clone(),
            summary: self.summary.clone(),
            final_x: self.final_x.clone(),
            final_y: self.final_y.clone(),
        })
    }

    pub fn from_pickle(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let s: SimState = crate::pickle::loads(py, "SimResult", data)?;
        let k = s.t.len();
        let m = &s.names;
        let shape = |v: &Vec<f64>, cols: usize| v.len() == k * cols;
        if !(shape(&s.states, m.states.len())
            && shape(&s.outputs, m.outputs.len())
            && shape(&s.inputs, m.inputs.len())
            && shape(&s.loads, m.loads.len()))
        {
            return Err(crate::errors::flexair_error(
                py,
                "cannot unpickle flexair.SimResult: damaged data (array sizes do not match the signals)".into(),
            ));
        }
        let (n, mi, p, l) = (
            m.states.len(),
            m.inputs.len(),
            m.outputs.len(),
            m.loads.len(),
        );
        Ok(Self {
            t: PyArray1::from_vec(py, s.t).unbind(),
            states: array2(py, s.states, k, n)?.unbind(),
            outputs: array2(py, s.outputs, k, p)?.unbind(),
            inputs: array2(py, s.inputs, k, mi)?.unbind(),
            loads: array2(py, s.loads, k, l)?.unbind(),
            solver: s.solver,
            dt: s.dt,
            log: s.log,
            model: Arc::new(s.names),
            summary: s.summary,
            final_x: s.final_x,
            final_y: s.final_y,
        })
    }
}

fn columns<'py>(
    py: Python<'py>,
    s: &Signals,
    a: &Bound<'py, PyArray2<f64>>,
    group: &str,
    into: &Bound<'py, PyDict>,
) -> PyResult<()> {
    use pyo3::types::PySlice;
    for (j, sig) in s.signals.iter().enumerate() {
        let col = a.get_item((PySlice::full(py), j))?.call_method0("copy")?;
        into.set_item((group, &sig.name), col)?;
    }
    Ok(())
}

#[pymethods]
impl PySimResult {
    /// State names (columns of `states`).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.model.states.names()
    }
    /// State units.
    #[getter]
    fn state_units(&self) -> Vec<String> {
        self.model.states.units()
    }
    /// Input names (columns of `inputs`).
    #[getter]
    fn input_names(&self) -> Vec<String> {
        self.model.inputs.names()
    }
    /// Input units.
    #[getter]
    fn input_units(&self) -> Vec<String> {
        self.model.inputs.units()
    }
    /// Output names (columns of `outputs`).
    #[getter]
    fn output_names(&self) -> Vec<String> {
        self.model.outputs.names()
    }
    /// Output units.
    #[getter]
    fn output_units(&self) -> Vec<String> {
        self.model.outputs.units()
    }
    /// Load names (columns of `loads`).
    #[getter]
    fn load_names(&self) -> Vec<String> {
        self.model.loads.names()
    }
    /// Load units.
    #[getter]
    fn load_units(&self) -> Vec<String> {
        self.model.loads.units()
    }
    /// Run summary, as the "summary" of `flexair simulate --json`: steps, final_time, nz_min,
    /// nz_max, wall_time_s, real_time_factor, stats (solver statistics).
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        guard(py, || crate::convert::json_to_py(py, &self.summary))
    }
    /// Final state by name (as "final_state" of `flexair simulate --json`).
    #[getter]
    fn final_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || named(py, &self.model.states, &self.final_x))
    }
    /// Final outputs by name (as "final_outputs" of `flexair simulate --json`).
    #[getter]
    fn final_outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || named(py, &self.model.outputs, &self.final_y))
    }
    /// A `pandas.DataFrame` indexed by time `t` with two-level columns (group, name), groups
    /// "states", "outputs", "inputs", "loads": `df["outputs", "alpha"]` (needs pandas). Units:
    /// `df.attrs["units"]["outputs"]["alpha"]` (and `["t"]` for the index).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            let pd = py.import("pandas").map_err(|e| {
                let err = PyImportError::new_err(
                    "SimResult.to_pandas() needs the pandas package (pip install pandas)",
                );
                err.set_cause(py, Some(e));
                err
            })?;
            let data = PyDict::new(py);
            columns(
                py,
                &self.model.states,
                self.states.bind(py),
                "states",
                &data,
            )?;
            columns(
                py,
                &self.model.outputs,
                self.outputs.bind(py),
                "outputs",
                &data,
            )?;
            columns(
                py,
                &self.model.inputs,
                self.inputs.bind(py),
                "inputs",
                &data,
            )?;
            columns(py, &self.model.loads, self.loads.bind(py), "loads", &data)?;
            let kw = PyDict::new(py);
            kw.set_item("name", "t")?;
            let index = pd.getattr("Index")?.call((self.t.bind(py),), Some(&kw))?;
            let kw = PyDict::new(py);
            kw.set_item("index", index)?;
            let df = pd.getattr("DataFrame")?.call((data,), Some(&kw))?;
            let units = PyDict::new(py);
            units.set_item("t", "s")?;
            for (group, s) in [
                ("states", &self.model.states),
                ("outputs", &self.model.outputs),
                ("inputs", &self.model.inputs),
                ("loads", &self.model.loads),
            ] {
                let g = PyDict::new(py);
                for sig in &s.signals {
                    g.set_item(&sig.name, &sig.unit)?;
                }
                units.set_item(group, g)?;
            }
            crate::flutter::with_units(&df, &units)?;
            Ok(df)
        })
    }
    fn __len__(&self, py: Python<'_>) -> usize {
        use numpy::PyUntypedArrayMethods;
        self.t.bind(py).len()
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let data = self.state_bytes(py).map_err(|e| {
            crate::errors::flexair_error(py, format!("cannot pickle flexair.SimResult: {e}"))
        })?;
        crate::pickle::reduce_bytes(py, "SimResult", &data)
    }
    /// Equal when every array, name and the summary are (bit for bit; NaN equals NaN).
    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PySimResult>().is_ok_and(|o| {
            let (a, b) = (o.get().state_bytes(py), self.state_bytes(py));
            a.is_ok() && a == b
        })
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        use numpy::PyUntypedArrayMethods;
        format!(
            "<flexair.SimResult {}: {} samples, {}, dt = {} s>",
            self.model.name,
            self.t.bind(py).len(),
            self.solver,
            self.dt
        )
    }
}
