//! One case of a study: the model with the case's parameters (built once and shared by the
//! worker threads), the task, and the row of result columns, the same columns and values as
//! `flexair.study.run` (crates/flexair-py/python/flexair/study.py; docs/python.md, "Studies").

use super::spec::{Case, Cell, StudySpec, Task};
use flexair_core::dynamics::Evaluator;
use flexair_core::flutter::job::{self, FlutterJob, Method, Speeds};
use flexair_core::flutter::worst::ParameterRange;
use flexair_core::flutter::{DEFAULT_TOLERANCE, FlutterOptions};
use flexair_core::linearize::{linearize, modal_analysis};
use flexair_core::run::TrimTargets;
use flexair_core::sim::scenario::EnvironmentSpec;
use flexair_core::trim::{OperatingPoint, TrimSettings, trim};
use flexair_core::{Error, LoadedAircraft};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Outputs reported by trim and linearize unless `options.outputs` names others (those the
/// aircraft lacks are left out), as `flexair.study.DEFAULT_OUTPUTS`.
pub const DEFAULT_OUTPUTS: [&str; 7] = ["alpha", "beta", "theta", "nz", "mach", "qbar", "eas"];

/// A row: column names and values, in order.
pub type Row = Vec<(String, Cell)>;

/// The result of one case: its result columns and, on failure, (error type, message).
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Result columns.
    pub columns: Row,
    /// The error's Python class name (`TrimError`, `InputError`, ...) and message.
    pub error: Option<(String, String)>,
}

/// The name of the Python exception class a core error becomes (crates/flexair-py errors.rs),
/// so that the CLI's `error_type` column equals the Python route's.
pub fn error_type(e: &Error) -> &'static str {
    match e {
        Error::Config(_) => "ConfigError",
        Error::Trim(_) => "TrimError",
        Error::NonFiniteState { .. }
        | Error::NewtonFailed { .. }
        | Error::StepSizeTooSmall { .. }
        | Error::TooManySteps { .. }
        | Error::Interrupted { .. } => "SimulationError",
        Error::InvalidArgument { .. }
        | Error::InvalidSetting { .. }
        | Error::UnknownSolver { .. }
        | Error::UnknownName { .. }
        | Error::UnknownParameter { .. } => "InputError",
        Error::Io { .. } | Error::Log { .. } => "FileError",
    }
}

/// Built models by their sorted parameters (values as bits).
type Built = HashMap<Vec<(String, u64)>, Arc<LoadedAircraft>>;

/// Models with a case's parameters set, shared by the threads of a study (at most 64 kept).
#[derive(Debug)]
pub struct Models {
    base: Arc<LoadedAircraft>,
    built: Mutex<Built>,
}

impl Models {
    /// The cache over the aircraft `base`.
    pub fn new(base: LoadedAircraft) -> Self {
        Self {
            base: Arc::new(base),
            built: Mutex::new(HashMap::new()),
        }
    }

    /// The aircraft with `params` set (built once per distinct set; two threads may build the
    /// same set at once, once each).
    pub fn get(&self, params: &[(String, f64)]) -> Result<Arc<LoadedAircraft>, Error> {
        if params.is_empty() {
            return Ok(Arc::clone(&self.base));
        }
        let mut key: Vec<(String, u64)> = params
            .iter()
            .map(|(k, v)| (k.clone(), v.to_bits()))
            .collect();
        key.sort();
        if let Some(m) = self.lock().get(&key) {
            return Ok(Arc::clone(m));
        }
        let m = Arc::new(self.base.with_params(params)?);
        let mut built = self.lock();
        if built.len() >= 64 {
            built.clear();
        }
        built.insert(key, Arc::clone(&m));
        Ok(m)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Built> {
        self.built.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Run `case` of `spec`: never an error (a failure is recorded in the outcome).
pub fn run_case(models: &Models, spec: &StudySpec, case: &Case) -> Outcome {
    let mut columns = Row::new();
    let r = models.get(&case.params).and_then(|ac| match spec.task {
        Task::Trim => trim_task(&ac, spec, case, &mut columns, false),
        Task::Linearize => trim_task(&ac, spec, case, &mut columns, true),
        Task::Flutter => flutter_task(&ac, case, &mut columns),
        Task::Gust => gust_task(&ac, case, &mut columns),
        Task::Simulate => simulate_task(&ac, spec, case, &mut columns),
    });
    match r {
        Ok(()) => Outcome {
            columns,
            error: None,
        },
        Err(e) => {
            let mut columns = Row::new();
            if let (Error::Trim(f), Task::Trim | Task::Linearize | Task::Simulate) = (&e, spec.task)
            {
                columns.push(("converged".into(), Cell::Bool(false)));
                columns.push(("iterations".into(), Cell::Int(f.iterations as i64)));
                columns.push(("residual_norm".into(), Cell::float(f.residual_norm)));
            }
            Outcome {
                columns,
                error: Some((error_type(&e).to_string(), e.to_string())),
            }
        }
    }
}

fn environment(case: &Case) -> EnvironmentSpec {
    let mut env = EnvironmentSpec::default();
    if let Some(w) = case.conditions.wind_n {
        env.wind_n_m_s = w;
    }
    env
}

fn evaluator(ac: &LoadedAircraft, env: &EnvironmentSpec) -> Result<Evaluator, Error> {
    let mut eval = Evaluator::new(Arc::clone(&ac.model));
    eval.env = flexair_core::run::steady_environment(env)?;
    Ok(eval)
}

fn trim_point(ac: &LoadedAircraft, case: &Case) -> Result<OperatingPoint, Error> {
    let c = &case.conditions;
    let env = environment(case);
    let mut eval = evaluator(ac, &env)?;
    let req = TrimTargets {
        airspeed: c.number("airspeed"),
        eas: c.number("eas"),
        mach: c.number("mach"),
        altitude: c.number("altitude"),
        gamma_deg: c.number("gamma_deg").unwrap_or(0.0),
        bank_deg: c.number("bank_deg"),
        turn_rate_deg_s: c.number("turn_rate_deg_s"),
        load_factor: c.number("load_factor"),
        sideslip_deg: c.number("sideslip_deg"),
        heading_deg: c.number("heading_deg").unwrap_or(0.0),
    }
    .request(&ac.model)?;
    trim(&mut eval, &req, &TrimSettings::default(), None)
}

fn trim_task(
    ac: &LoadedAircraft,
    spec: &StudySpec,
    case: &Case,
    row: &mut Row,
    lin: bool,
) -> Result<(), Error> {
    let m = &ac.model;
    let op = trim_point(ac, case)?;
    row.push(("converged".into(), Cell::Bool(true)));
    row.push(("iterations".into(), Cell::Int(op.iterations as i64)));
    row.push(("residual_norm".into(), Cell::float(op.residual_norm)));
    for (s, v) in m.inputs.signals.iter().zip(&op.u) {
        row.push((format!("input.{}", s.name), Cell::float(*v)));
    }
    row.extend(outputs(m, &op.y, spec.outputs.as_deref())?);
    if !lin {
        return Ok(());
    }
    let mut eval = evaluator(ac, &environment(case))?;
    let l = linearize(&mut eval, &op.x, &op.u)?;
    let modes = modal_analysis(m, &l)?;
    row.push(("n_states".into(), Cell::Int(l.states.signals.len() as i64)));
    row.push((
        "n_unstable".into(),
        Cell::Int(modes.iter().filter(|x| x.re > 0.0).count() as i64),
    ));
    let max_re = modes.iter().map(|x| x.re).reduce(f64::max);
    row.push(("max_real_eig".into(), Cell::opt(max_re)));
    let min_damping = modes
        .iter()
        .filter(|x| x.im != 0.0)
        .map(|x| x.damping_ratio)
        .reduce(f64::min);
    row.push(("min_damping_ratio".into(), Cell::opt(min_damping)));
    let mut seen = Vec::new();
    for x in &modes {
        if x.im < 0.0 || seen.contains(&&x.mode) {
            continue;
        }
        seen.push(&x.mode);
        row.push((
            format!("mode.{}.frequency_hz", x.mode),
            Cell::float(x.frequency_hz),
        ));
        row.push((
            format!("mode.{}.damping_ratio", x.mode),
            Cell::float(x.damping_ratio),
        ));
    }
    Ok(())
}

/// The `output.NAME` columns of the outputs `y`: `wanted`, or those of [`DEFAULT_OUTPUTS`] the
/// aircraft has.
fn outputs(
    m: &flexair_core::model::Model,
    y: &[f64],
    wanted: Option<&[String]>,
) -> Result<Row, Error> {
    let mut row = Row::new();
    let value = |n: &str| {
        m.outputs
            .signals
            .iter()
            .position(|s| s.name == n)
            .map(|i| y[i])
    };
    match wanted {
        None => {
            for n in DEFAULT_OUTPUTS {
                if let Some(v) = value(n) {
                    row.push((format!("output.{n}"), Cell::float(v)));
                }
            }
        }
        Some(names) => {
            for n in names {
                match value(n) {
                    Some(v) => row.push((format!("output.{n}"), Cell::float(v))),
                    None => {
                        let have: Vec<&str> = m
                            .outputs
                            .signals
                            .iter()
                            .take(8)
                            .map(|s| s.name.as_str())
                            .collect();
                        return Err(Error::invalid(
                            "options.outputs",
                            format!("unknown output {n:?} (the aircraft has {have:?}...)"),
                        ));
                    }
                }
            }
        }
    }
    Ok(row)
}

fn simulate_task(
    ac: &LoadedAircraft,
    spec: &StudySpec,
    case: &Case,
    row: &mut Row,
) -> Result<(), Error> {
    use flexair_core::run::{SimulationJob, Start};
    let c = &case.conditions;
    let op = trim_point(ac, case)?;
    let job = SimulationJob {
        scenario: flexair_core::sim::scenario::ScenarioSpec {
            environment: environment(case),
            ..Default::default()
        },
        duration: Some(c.number("duration").unwrap_or(10.0)),
        dt: Some(c.number("dt").unwrap_or(0.001)),
        solver: Some(c.string("solver").unwrap_or("rk4").to_string()),
        rtol: c.number("rtol"),
        atol: c.number("atol"),
        log_every: Some(c.int("log_every").unwrap_or(1)),
        inputs: c.inputs.clone(),
        start: Start::State {
            x: op.x.clone(),
            u: Some(op.u.clone()),
        },
        log: None,
        force: c.flag("force").unwrap_or(false),
        in_memory: true,
        ..Default::default()
    };
    let prepared = flexair_core::run::prepare(ac, &job)?;
    let mut last_y: Vec<f64> = Vec::new();
    let mut observe = |s: &flexair_core::sim::Sample| -> Result<(), Error> {
        last_y.clear();
        last_y.extend_from_slice(s.y);
        Ok(())
    };
    let outcome = prepared.execute::<Error>(None, &mut observe, None)?;
    let sm = &outcome.summary;
    row.push(("steps".into(), Cell::Int(sm.steps as i64)));
    row.push(("final_time".into(), Cell::float(sm.final_time)));
    row.push(("nz_min".into(), Cell::float(sm.nz_min)));
    row.push(("nz_max".into(), Cell::float(sm.nz_max)));
    for (k, v) in outputs(&ac.model, &last_y, spec.outputs.as_deref())? {
        row.push((format!("final.{k}"), v));
    }
    Ok(())
}

fn flutter_task(ac: &LoadedAircraft, case: &Case, row: &mut Row) -> Result<(), Error> {
    let c = &case.conditions;
    let speeds = match (c.sweep("speeds"), c.sweep("mach")) {
        (Some(s), None) => Speeds::True(s.to_vec()),
        (None, Some(m)) => Speeds::Mach(m.to_vec()),
        _ => return Err(Error::invalid("speeds", "give speeds or mach (not both)")),
    };
    let gain_sweep = match (c.sweep("gain_sweep"), c.string("law")) {
        (Some(g), Some(law)) => Some((law.to_string(), g.to_vec())),
        (None, None) => None,
        (Some(_), None) => return Err(Error::invalid("gain_sweep", "needs law=NAME")),
        (None, Some(_)) => {
            return Err(Error::invalid(
                "law",
                "is the control law of gain_sweep (give gain_sweep too)",
            ));
        }
    };
    let method = match c.string("method").unwrap_or("ss") {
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
    let altitude = c
        .number("altitude")
        .ok_or_else(|| Error::invalid("altitude", "every case (or options) needs an altitude"))?;
    let job = FlutterJob {
        method,
        speeds,
        gain_sweep,
        open_loop: c.flag("open_loop").unwrap_or(false),
        options: FlutterOptions {
            clamped: c.flag("clamped").unwrap_or(false),
            tolerance: c.number("tolerance").unwrap_or(DEFAULT_TOLERANCE),
            // One thread per case: the study keeps every core busy (as flexair.study).
            threads: c.int("threads").unwrap_or(1),
            eigensolver: c.string("eigensolver").unwrap_or("auto").parse()?,
            strict: c.flag("strict").unwrap_or(false),
            environment: flexair_core::run::steady_environment(&environment(case))?,
            ..FlutterOptions::at_altitude(altitude)
        },
        worst_case: c
            .worst_case
            .iter()
            .map(|s| ParameterRange::parse(s))
            .collect::<Result<_, _>>()?,
        verify: None,
    };
    let report = job::run(ac, &job)?;
    let j = job::to_json(&report, &ac.source.file);
    let cell = |k: &str| json_cell(j.get(k).unwrap_or(&serde_json::Value::Null));
    let len = |k: &str| j.get(k).and_then(|v| v.as_array()).map_or(0, Vec::len) as i64;
    row.push(("flutter_speed".into(), cell("flutter_speed")));
    row.push(("flutter_mach".into(), cell("flutter_mach")));
    row.push(("flutter_frequency_hz".into(), cell("flutter_frequency_hz")));
    row.push(("flutter_gain".into(), cell("flutter_gain")));
    row.push(("flutter_mode".into(), cell("mode")));
    row.push(("divergence_speed".into(), cell("divergence_speed")));
    row.push(("n_onsets".into(), Cell::Int(len("instabilities"))));
    row.push(("n_points".into(), Cell::Int(len("sweep"))));
    Ok(())
}

fn gust_task(ac: &LoadedAircraft, case: &Case, row: &mut Row) -> Result<(), Error> {
    use flexair_core::gust_family::{self, FamilyDirection, GustAmplitude, GustFamily};
    let c = &case.conditions;
    let amplitude = match (c.string("design"), c.number("amplitude_m_s")) {
        (Some("cs25"), None) => GustAmplitude::Cs25(c.cs25.clone().ok_or_else(|| {
            Error::invalid(
                "cs25",
                "design=\"cs25\" needs cs25={\"z_mo_m\", \"mlw_kg\", \"mtow_kg\", \"mzfw_kg\"}",
            )
        })?),
        (None, Some(u)) => GustAmplitude::Given(u),
        (Some(d), None) => {
            return Err(Error::invalid(
                "design",
                format!("expected \"cs25\", found {d:?}"),
            ));
        }
        _ => {
            return Err(Error::invalid(
                "amplitude_m_s",
                "give amplitude_m_s or design=\"cs25\" (with cs25={...}), not both",
            ));
        }
    };
    let mut fam = GustFamily::new(
        c.sweep("gradients")
            .map(<[f64]>::to_vec)
            .unwrap_or_else(|| GustFamily::gradients(9.0, 107.0, 10)),
        amplitude,
    );
    fam.direction = if c.flag("lateral").unwrap_or(false) {
        FamilyDirection::Lateral
    } else {
        FamilyDirection::Vertical
    };
    fam.duration_s = c.number("duration").unwrap_or(10.0);
    fam.dt_s = c.number("dt").unwrap_or(0.001);
    fam.solver = c.string("solver").unwrap_or("rk4").to_string();
    fam.start_s = c.number("start").unwrap_or(0.0);
    // One thread per case: the study keeps every core busy (as flexair.study).
    fam.threads = c.int("threads").unwrap_or(1);
    let targets = TrimTargets {
        airspeed: c.number("airspeed"),
        eas: c.number("eas"),
        mach: c.number("mach"),
        altitude: c.number("altitude"),
        ..TrimTargets::default()
    };
    let r = gust_family::trim_and_run(&ac.model, &environment(case), &targets, &fam)?;
    let j = gust_family::to_json(&r);
    let null = serde_json::Value::Null;
    let nz = j.get("nz").unwrap_or(&null);
    let n_cases = j
        .get("cases")
        .and_then(|v| v.as_array())
        .map_or(0, Vec::len);
    row.push(("n_cases".into(), Cell::Int(n_cases as i64)));
    for (col, key) in [
        ("nz_max", "max"),
        ("nz_min", "min"),
        ("nz_gradient_m_max", "gradient_m_max"),
        ("nz_gradient_m_min", "gradient_m_min"),
    ] {
        row.push((col.into(), json_cell(nz.get(key).unwrap_or(&null))));
    }
    // Stations and components in sorted order (serde_json's map is sorted, as Python's sorted()).
    if let Some(stations) = j.get("stations").and_then(|v| v.as_object()) {
        for (st, comps) in stations {
            for (comp, e) in comps.as_object().into_iter().flatten() {
                for k in ["max", "min"] {
                    row.push((
                        format!("load.{st}.{comp}.{k}"),
                        json_cell(e.get(k).unwrap_or(&null)),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// A JSON scalar as a cell (as the Python module converts JSON: integers stay integers).
fn json_cell(v: &serde_json::Value) -> Cell {
    use serde_json::Value;
    match v {
        Value::Bool(b) => Cell::Bool(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => Cell::Int(i),
            None => Cell::float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => Cell::Str(s.clone()),
        _ => Cell::Null,
    }
}
