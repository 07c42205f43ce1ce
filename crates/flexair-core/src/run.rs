//! The run layer shared by the command line and Python: a simulation job (scenario file,
//! flags, keyword arguments) becomes an optional trim, a simulator, a logger and a summary.
//! The faces only parse their arguments and print; every default, conversion and check is
//! here, so `flexair simulate` and `Aircraft.simulate` run the same computation.
//!
//! - [`TrimTargets`]: the trim targets as the faces take them (speed as true airspeed, EAS or
//!   Mach; altitude; flight-path angle; at most one manoeuvre), with the defaults of the file's
//!   initial condition.
//! - [`SimulationJob`] -> [`prepare`] (all validation, before any file is created) ->
//!   [`Prepared::execute`] (the loop, the MCAP log with its standard metadata, the outcome).
//!
//! Settings resolve as: flag (or keyword) if given, else the scenario file's value, else the
//! default of [`crate::sim::scenario::SimulationSpec`]. The inputs are the scenario's signals
//! followed by the job's; the constant wind is the job's, else the scenario's, else calm. The
//! rest of the environment (atmosphere, gravity, gusts, turbulence) is the scenario's: a trim
//! runs in its steady part (disturbances held at zero), the simulation in all of it, with the
//! gusts' and turbulence's defaults (airspeed, altitude, heading) taken from the start state.
//!
//! Work limits: [`prepare`] estimates the work ([`Estimate`]: steps, samples, log size, memory
//! of recorded samples) and refuses a job beyond [`MAX_STEPS`], [`MAX_LOG_BYTES`] or
//! [`MAX_MEMORY_BYTES`] unless it is forced (`--force`, `force=True`).
//!
//! Outputs: [`check_output`] refuses a path that cannot be written (a folder, a file where a
//! folder is needed, the aircraft file itself) before any work; [`write_atomic`] writes a whole
//! file under a temporary name and renames it, so a file at the final name is always complete.
//! Logs are written as `NAME.partial` and renamed when finished (see [`crate::log`]).

use crate::LoadedAircraft;
use crate::dynamics::Environment;
use crate::dynamics::Evaluator;
use crate::error::Error;
use crate::integrate::SolverSettings;
use crate::log::{LogEvent, LogInfo, McapLogger, ThreadedLogger};
use crate::model::Model;
use crate::sim::environment::{self as senv, Start as EnvStart};
use crate::sim::scenario::{EnvironmentSpec, ScenarioSpec};
use crate::sim::{InputSignalSpec, InputSource, RunSummary, Sample, Schedule, Simulator};
use crate::spec::load::Format;
use crate::trim::{Maneuver, OperatingPoint, SpeedTarget, TrimRequest, TrimSettings, trim};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Trim targets as the faces take them (module docs). Angles in degrees, as on the command
/// line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrimTargets {
    /// True airspeed (m/s).
    pub airspeed: Option<f64>,
    /// Equivalent airspeed (m/s).
    pub eas: Option<f64>,
    /// Mach number.
    pub mach: Option<f64>,
    /// Geometric altitude (m). Default: the file's initial altitude.
    pub altitude: Option<f64>,
    /// Flight-path angle (deg). Default 0.
    pub gamma_deg: f64,
    /// Coordinated turn at this bank angle (deg).
    pub bank_deg: Option<f64>,
    /// Coordinated turn at this turn rate (deg/s).
    pub turn_rate_deg_s: Option<f64>,
    /// Symmetric pull-up at this load factor.
    pub load_factor: Option<f64>,
    /// Steady heading sideslip (deg).
    pub sideslip_deg: Option<f64>,
    /// Heading (deg). Default 0.
    pub heading_deg: f64,
}

impl TrimTargets {
    /// Whether a speed is given.
    pub fn has_speed(&self) -> bool {
        self.airspeed.is_some() || self.eas.is_some() || self.mach.is_some()
    }

    /// The trim request for `model`: speed (true airspeed by default) and altitude default to
    /// the file's initial condition; at most one speed and one manoeuvre.
    pub fn request(&self, model: &Model) -> Result<TrimRequest, Error> {
        let speed = match (self.airspeed, self.eas, self.mach) {
            (Some(v), None, None) => SpeedTarget::True(v),
            (None, Some(v), None) => SpeedTarget::Equivalent(v),
            (None, None, Some(m)) => SpeedTarget::Mach(m),
            (None, None, None) => SpeedTarget::True(model.initial.airspeed),
            _ => {
                return Err(Error::invalid(
                    "trim target",
                    "give at most one of airspeed, eas, mach",
                ));
            }
        };
        let maneuver = match (
            self.bank_deg,
            self.turn_rate_deg_s,
            self.load_factor,
            self.sideslip_deg,
        ) {
            (None, None, None, None) => Maneuver::WingsLevel,
            (Some(b), None, None, None) => Maneuver::Bank(b.to_radians()),
            (None, Some(r), None, None) => Maneuver::TurnRate(r.to_radians()),
            (None, None, Some(n), None) => Maneuver::LoadFactor(n),
            (None, None, None, Some(b)) => Maneuver::Sideslip(b.to_radians()),
            _ => {
                return Err(Error::invalid(
                    "trim target",
                    "give at most one of bank_deg, turn_rate_deg_s, load_factor, sideslip_deg",
                ));
            }
        };
        let req = TrimRequest {
            speed,
            altitude: self.altitude.unwrap_or(-model.initial.pos_n.z),
            gamma: self.gamma_deg.to_radians(),
            maneuver,
            heading: self.heading_deg.to_radians(),
        };
        req.validate()?;
        Ok(req)
    }
}

/// Trim `model` for `targets` in the wind `wind_n` (NED, m/s) with the default settings.
pub fn trim_for(
    model: &Arc<Model>,
    targets: &TrimTargets,
    wind_n: [f64; 3],
) -> Result<OperatingPoint, Error> {
    let env = Environment {
        wind_n: checked_wind(wind_n, "wind")?.into(),
        ..Environment::default()
    };
    trim_in(model, targets, &env)
}

/// Trim `model` for `targets` in the steady part of `env` (its time-varying wind field is a
/// disturbance, held at zero) with the default settings.
pub fn trim_in(
    model: &Arc<Model>,
    targets: &TrimTargets,
    env: &Environment,
) -> Result<OperatingPoint, Error> {
    let req = targets.request(model)?;
    let mut e = Evaluator::new(Arc::clone(model));
    e.env = env.steady();
    trim(&mut e, &req, &TrimSettings::default(), None)
}

/// The steady environment (atmosphere, gravity, constant wind) of a scenario's environment
/// section, checked (errors name the field paths; [`crate::sim::scenario::read`] has already
/// located them in a file).
pub fn steady_environment(spec: &EnvironmentSpec) -> Result<Environment, Error> {
    senv::steady(spec)
}

/// Where a simulation starts.
#[derive(Debug, Clone, Default)]
pub enum Start {
    /// The file's initial condition (`[initial]`).
    #[default]
    Initial,
    /// A trim for these targets (in the job's wind).
    Trim(TrimTargets),
    /// A state and inputs (inputs: the file's initial inputs when None).
    State {
        /// Full state.
        x: Vec<f64>,
        /// Inputs.
        u: Option<Vec<f64>>,
    },
}

/// Where the log goes and what it records about how it was made.
#[derive(Debug, Clone, Default)]
pub struct LogTarget {
    /// The MCAP file.
    pub path: PathBuf,
    /// How the run was asked for (the command line, or the Python call).
    pub command_line: String,
    /// The aircraft file as the user named it.
    pub aircraft_file: String,
    /// Name of the attachment (the aircraft file's name).
    pub attachment_name: String,
}

/// A simulation as the faces describe it (module docs).
#[derive(Debug, Clone, Default)]
pub struct SimulationJob {
    /// The scenario (defaults when there is no scenario file).
    pub scenario: ScenarioSpec,
    /// Simulated time (s).
    pub duration: Option<f64>,
    /// Step and output interval (s).
    pub dt: Option<f64>,
    /// Integrator name.
    pub solver: Option<String>,
    /// Relative tolerance of adaptive solvers.
    pub rtol: Option<f64>,
    /// Absolute tolerance of adaptive solvers.
    pub atol: Option<f64>,
    /// Log (and sample) every N-th step.
    pub log_every: Option<usize>,
    /// Input signals added after the scenario's.
    pub inputs: Vec<InputSignalSpec>,
    /// Constant wind in NED (m/s).
    pub wind_n: Option<[f64; 3]>,
    /// Where it starts.
    pub start: Start,
    /// The MCAP log, if any.
    pub log: Option<LogTarget>,
    /// Run even beyond the work limits ([`MAX_STEPS`], [`MAX_LOG_BYTES`],
    /// [`MAX_MEMORY_BYTES`]).
    pub force: bool,
    /// The caller keeps every sample in memory (Python's `SimResult`): the memory of the
    /// recorded samples is checked against [`MAX_MEMORY_BYTES`].
    pub in_memory: bool,
}

/// Most steps a simulation takes unless forced: 10^8 (about 15 minutes of RK4 on the
/// 36-state transport with a release build; a 1-hour flight at a 1 kHz step is 3.6 10^6).
pub const MAX_STEPS: u64 = 100_000_000;

/// Largest estimated log file unless forced: 2 GB ([`Estimate::log_bytes`]).
pub const MAX_LOG_BYTES: u64 = 2_000_000_000;

/// Largest estimated memory of the samples a caller records unless forced: 4 GB
/// ([`Estimate::memory_bytes`]).
pub const MAX_MEMORY_BYTES: u64 = 4_000_000_000;

/// The work a simulation asks for, estimated before it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Simulated time (s).
    pub duration: f64,
    /// Step (s).
    pub dt: f64,
    /// Integration steps: ceil(duration / dt).
    pub steps: f64,
    /// Samples (logged, observed): steps / log_every + 1.
    pub samples: f64,
    /// Bytes of one sample in the log: the message index entries of its four messages (16 bytes
    /// each, not compressed) and their records (31-byte headers and the JSON text of the signals
    /// as written, values counted at 22 characters) compressed 6 times (zstd level 1 compresses
    /// flexair logs 8 to 9 times: on the example aircraft this estimate is 1.3 to 1.45 times
    /// the size of the file written).
    pub log_bytes_per_sample: f64,
    /// Estimated log size (bytes): samples x `log_bytes_per_sample`.
    pub log_bytes: f64,
    /// Memory of the samples when a caller records them all (8 bytes per value).
    pub memory_bytes: f64,
}

impl Estimate {
    /// The estimate for `model` run for `duration` s at step `dt`, sampled every `log_every`
    /// steps (all positive and finite).
    pub fn new(model: &Model, duration: f64, dt: f64, log_every: usize) -> Self {
        let steps = (duration / dt - 1e-9).ceil().max(0.0);
        let samples = (steps / log_every.max(1) as f64).floor() + 1.0;
        // Per message: message index entry 16 bytes (outside the compressed chunks); record
        // header (opcode, length, channel, sequence, two times) 31 bytes and the JSON
        // `{"t":T,"name":value,...}` inside them.
        let sets = [&model.states, &model.outputs, &model.inputs, &model.loads];
        let (mut index, mut records) = (0.0, 0.0);
        let mut values = 1.0;
        for set in sets {
            index += 16.0;
            records += 31.0 + 5.0 + 22.0 + 1.0;
            for sig in &set.signals {
                records += sig.name.len() as f64 + 4.0 + 22.0;
                values += 1.0;
            }
        }
        let per_sample = index + records / 6.0;
        Self {
            duration,
            dt,
            steps,
            samples,
            log_bytes_per_sample: per_sample,
            log_bytes: samples * per_sample,
            memory_bytes: samples * values * 8.0,
        }
    }

    /// Refuse what is beyond the limits: `log` when a log is written, `in_memory` when the
    /// samples are recorded. The message names the estimate, the limit and how to go on.
    pub fn check(&self, log: bool, in_memory: bool) -> Result<(), Error> {
        let over = |field: &str, message: String, remedy: &str| {
            Err(Error::InvalidSetting {
                field: field.into(),
                message: format!(
                    "{message}; {remedy}, or run it anyway with --force (Python: force=True)"
                ),
            })
        };
        if self.steps > MAX_STEPS as f64 {
            return over(
                "duration",
                format!(
                    "the run would take {} steps (duration {} s / dt {} s), more than the limit of {}",
                    human_count(self.steps),
                    short(self.duration),
                    short(self.dt),
                    human_count(MAX_STEPS as f64)
                ),
                "shorten the run or take a longer step",
            );
        }
        if log && self.log_bytes > MAX_LOG_BYTES as f64 {
            return over(
                "log",
                format!(
                    "the log would be about {} ({} samples of about {} bytes), more than the limit of {}",
                    human_bytes(self.log_bytes),
                    human_count(self.samples),
                    self.log_bytes_per_sample.round(),
                    human_bytes(MAX_LOG_BYTES as f64)
                ),
                "log less often (log_every), shorten the run or take a longer step",
            );
        }
        if in_memory && self.memory_bytes > MAX_MEMORY_BYTES as f64 {
            return over(
                "memory",
                format!(
                    "recording {} samples would take about {} of memory, more than the limit of {}",
                    human_count(self.samples),
                    human_bytes(self.memory_bytes),
                    human_bytes(MAX_MEMORY_BYTES as f64)
                ),
                "sample less often (log_every), shorten the run or take a longer step",
            );
        }
        Ok(())
    }
}

/// A number for messages: `10`, `0.001`, `1e-12`, `1e300`.
fn short(x: f64) -> String {
    if x == 0.0 || (1e-4..1e10).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A count for messages: `123456`, `100000000`, `1.2e13`.
fn human_count(n: f64) -> String {
    if n <= 1e9 {
        format!("{n:.0}")
    } else {
        format!("{n:.2e}")
    }
}

/// Bytes for messages: `512 B`, `3.4 MB`, `2.0 GB`, `1.2e15 B`.
fn human_bytes(b: f64) -> String {
    match b {
        b if b < 1e3 => format!("{b:.0} B"),
        b if b < 1e6 => format!("{:.1} kB", b / 1e3),
        b if b < 1e9 => format!("{:.1} MB", b / 1e6),
        b if b < 1e13 => format!("{:.1} GB", b / 1e9),
        b => format!("{b:.1e} B"),
    }
}

/// Refuse an output path `path` (of the flag or keyword `what`) that cannot be written or must
/// not be: an empty name, a folder, a path through an existing file (`afile/x.mcap`), both
/// [`Error::Io`] naming `path`; or one of `protected` (each with what it is: `"the aircraft
/// file"`, `"the --plot file"`), [`Error::InvalidArgument`]. Missing folders are fine: they are
/// created when the output is written. Nothing is created here.
pub fn check_output(what: &str, path: &Path, protected: &[(&Path, &str)]) -> Result<(), Error> {
    let shown = path.display();
    let io = |kind: std::io::ErrorKind, m: String| {
        Err(Error::Io {
            path: shown.to_string(),
            source: std::io::Error::new(kind, m),
        })
    };
    if path.as_os_str().is_empty() {
        return Err(Error::invalid(
            what,
            "expected a file name, found an empty path",
        ));
    }
    if path.file_name().is_none() || path.is_dir() {
        return io(
            std::io::ErrorKind::IsADirectory,
            format!("is a folder, not a file ({what})"),
        );
    }
    for dir in path.ancestors().skip(1) {
        if dir.as_os_str().is_empty() {
            break;
        }
        match std::fs::metadata(dir) {
            Ok(m) if m.is_dir() => break,
            Ok(_) => {
                return io(
                    std::io::ErrorKind::NotADirectory,
                    format!("`{}` is a file, not a folder ({what})", dir.display()),
                );
            }
            Err(_) => {}
        }
    }
    for (p, label) in protected {
        if same_file(path, p) {
            return Err(Error::invalid(
                what,
                format!("`{shown}` is {label}; choose another file"),
            ));
        }
    }
    Ok(())
}

/// Whether `a` and `b` name the same file: the same file on disk, or (when one does not
/// exist) the same absolute path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        (Err(_), Err(_)) => match (std::path::absolute(a), std::path::absolute(b)) {
            (Ok(x), Ok(y)) => normalize(&x) == normalize(&y),
            _ => false,
        },
        _ => false,
    }
}

fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// The temporary sibling `path` is written under before it is renamed: `.NAME.tmp-PID` in the
/// same folder (the same file system, so the rename is atomic).
pub fn temporary_sibling(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

/// Write `bytes` to `path` whole or not at all: missing folders are created, the bytes go to a
/// temporary sibling, are forced to disk and renamed to `path` (an existing `path` is replaced
/// only then). Errors name `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write as _;
    let io = |source| Error::Io {
        path: path.display().to_string(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let tmp = temporary_sibling(path, "tmp");
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// A validated simulation, ready to run: nothing has been written yet.
#[derive(Debug)]
pub struct Prepared {
    /// The model.
    pub model: Arc<Model>,
    /// Simulated time (s).
    pub duration: f64,
    /// Step (s).
    pub dt: f64,
    /// Integrator name.
    pub solver: String,
    /// Solver settings.
    pub settings: SolverSettings,
    /// Sample (and log) every N-th step.
    pub log_every: usize,
    /// The input schedule (added to the base inputs).
    pub schedule: Schedule,
    /// The base inputs.
    pub base: Vec<f64>,
    /// The constant wind (NED, m/s).
    pub wind_n: [f64; 3],
    /// The environment of the run (with the gusts and turbulence resolved for its start).
    pub environment: Environment,
    /// The environment section in effect (the scenario's, with the job's constant wind).
    pub environment_spec: EnvironmentSpec,
    /// The trim the run starts from, when it was asked for.
    pub trim: Option<OperatingPoint>,
    /// The simulator at the initial state.
    pub simulator: Simulator,
    log: Option<(PathBuf, LogInfo)>,
}

/// What a finished run hands back.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The summary (steps, times, load-factor range, solver statistics).
    pub summary: RunSummary,
    /// Final state.
    pub state: Vec<f64>,
    /// Outputs at the final time.
    pub outputs: Vec<f64>,
}

fn checked_wind(w: [f64; 3], what: &str) -> Result<[f64; 3], Error> {
    if w.iter().all(|v| v.is_finite()) {
        Ok(w)
    } else {
        Err(Error::invalid(
            what,
            format!("expected finite north, east, down components in m/s, found {w:?}"),
        ))
    }
}

/// The input schedule of `specs` for `model` (errors list every bad field).
pub fn schedule(model: &Model, specs: &[InputSignalSpec]) -> Result<Schedule, Error> {
    Schedule::build(specs, &model.inputs.names(), "inputs").map_err(|errs| {
        Error::invalid(
            "input schedule",
            errs.into_iter()
                .map(|(p, m)| format!("{p}: {m}"))
                .collect::<Vec<_>>()
                .join("; "),
        )
    })
}

/// Validate `job` on `a` and build the simulator (trimming first when asked for). Nothing is
/// written: a job refused here leaves no file behind.
pub fn prepare(a: &LoadedAircraft, job: &SimulationJob) -> Result<Prepared, Error> {
    let model = Arc::clone(&a.model);
    let sc = &job.scenario.simulation;
    let duration = job.duration.unwrap_or(sc.duration_s);
    let dt = job.dt.unwrap_or(sc.dt_s);
    let solver = job.solver.clone().unwrap_or_else(|| sc.solver.clone());
    let log_every = job.log_every.unwrap_or(sc.log_every);
    let setting = |field: &str, message: String| {
        Err(Error::InvalidSetting {
            field: field.into(),
            message,
        })
    };
    if a.source.spec.initial.is_none() {
        return Err(Error::invalid(
            "initial",
            "a clamped model without [initial] has no flight condition to simulate: give initial.altitude_m and initial.airspeed_m_s",
        ));
    }
    if !(duration.is_finite() && duration >= 0.0) {
        return setting(
            "duration",
            format!("expected a non-negative finite duration (s), found {duration}"),
        );
    }
    if !(dt.is_finite() && dt > 0.0) {
        return setting(
            "dt",
            format!("expected a positive finite step (s), found {dt}"),
        );
    }
    if log_every == 0 {
        return setting(
            "log_every",
            "expected at least 1 (sample every N-th step), found 0".into(),
        );
    }
    let mut settings = SolverSettings::default();
    for (name, given, slot) in [
        ("rtol", job.rtol, &mut settings.rtol),
        ("atol", job.atol, &mut settings.atol),
    ] {
        if let Some(v) = given {
            if !(v.is_finite() && v > 0.0) {
                return setting(
                    name,
                    format!("expected a positive finite tolerance, found {v}"),
                );
            }
            *slot = v;
        }
    }
    if !job.force {
        Estimate::new(&model, duration, dt, log_every).check(job.log.is_some(), job.in_memory)?;
    }
    let mut specs = job.scenario.inputs.clone();
    specs.extend(job.inputs.iter().cloned());
    let schedule = schedule(&model, &specs)?;
    let mut env_spec = job.scenario.environment.clone();
    let problems = senv::check(&env_spec, "environment.");
    if !problems.is_empty() {
        return Err(senv::unlocated("<scenario>", problems));
    }
    env_spec.wind_n_m_s = match job.wind_n {
        Some(w) => checked_wind(w, "wind")?,
        None => checked_wind(env_spec.wind_n_m_s, "environment.wind_n_m_s")?,
    };
    let wind_n = env_spec.wind_n_m_s;
    let steady = senv::steady(&env_spec)?;
    if let Some(l) = &job.log {
        check_output(
            "log",
            &l.path,
            &[(Path::new(&l.aircraft_file), "the aircraft file")],
        )?;
        crate::log::check_signal_names(&l.path, &model)?;
    }
    let mut eval = Evaluator::new(Arc::clone(&model));
    eval.env = steady.clone();
    let (x0, base, trim_op) = match &job.start {
        Start::Initial => (eval.initial_state(), model.initial.inputs.clone(), None),
        Start::Trim(targets) => {
            let req = targets.request(&model)?;
            let op = trim(&mut eval, &req, &TrimSettings::default(), None)?;
            (op.x.clone(), op.u.clone(), Some(op))
        }
        Start::State { x, u } => (
            x.clone(),
            u.clone().unwrap_or_else(|| model.initial.inputs.clone()),
            None,
        ),
    };
    if x0.len() != model.n_states() {
        return Err(Error::invalid(
            "initial state",
            format!("expected {} values, found {}", model.n_states(), x0.len()),
        ));
    }
    let environment = if env_spec.has_field() {
        senv::build(&env_spec, &EnvStart::of_state(&model, &steady.wind_n, &x0))?
    } else {
        steady
    };
    eval.env = environment.clone();
    let simulator = Simulator::new(eval, x0, dt, &solver, &settings)?;
    let log = job.log.as_ref().map(|l| {
        let mut info = log_info(a, l, &solver, dt, duration, log_every, &settings);
        record_environment(&env_spec, &mut info.metadata);
        (l.path.clone(), info)
    });
    Ok(Prepared {
        model,
        duration,
        dt,
        solver,
        settings,
        log_every,
        schedule,
        base,
        wind_n,
        environment,
        environment_spec: env_spec,
        trim: trim_op,
        simulator,
        log,
    })
}

/// The standard metadata of a simulation log.
#[allow(clippy::too_many_arguments)]
fn log_info(
    a: &LoadedAircraft,
    l: &LogTarget,
    solver: &str,
    dt: f64,
    duration: f64,
    log_every: usize,
    settings: &SolverSettings,
) -> LogInfo {
    let mut info = LogInfo {
        aircraft_name: l.attachment_name.clone(),
        aircraft_text: a.source.source.clone(),
        aircraft_media_type: match a.source.format {
            Format::Toml => "application/toml".into(),
            Format::Yaml => "application/yaml".into(),
        },
        external: a.source.external.clone(),
        ..Default::default()
    };
    let md = &mut info.metadata;
    md.insert("solver".into(), solver.to_string());
    md.insert("dt_s".into(), dt.to_string());
    md.insert("duration_s".into(), duration.to_string());
    md.insert("log_every".into(), log_every.to_string());
    md.insert("rtol".into(), settings.rtol.to_string());
    md.insert("atol".into(), settings.atol.to_string());
    md.insert("command_line".into(), l.command_line.clone());
    md.insert("aircraft_file".into(), l.aircraft_file.clone());
    record_parameters(a, md);
    info
}

/// The environment of a run as log metadata: `environment` (the section in effect as JSON:
/// atmosphere, gravity, wind, gusts, turbulence) and, with turbulence, `turbulence_seed`.
pub fn record_environment(
    spec: &EnvironmentSpec,
    md: &mut std::collections::BTreeMap<String, String>,
) {
    md.insert(
        "environment".into(),
        serde_json::to_string(spec).unwrap_or_default(),
    );
    if let Some(t) = &spec.turbulence {
        md.insert("turbulence_seed".into(), t.seed.to_string());
    }
}

/// The named parameters changed since the attached aircraft text was loaded, as metadata
/// `parameters` (`PATH=VALUE` per line), so that a log records the aircraft it ran.
pub fn record_parameters(a: &LoadedAircraft, md: &mut std::collections::BTreeMap<String, String>) {
    if !a.parameters.is_empty() {
        let text: Vec<String> = a
            .parameters
            .iter()
            .map(|(p, v)| format!("{p}={v}"))
            .collect();
        md.insert("parameters".into(), text.join("\n"));
    }
}

/// An error a run can end with: the core's [`Error`], or a caller's own that wraps it (a Python
/// exception raised by an input callable, say). Its [`LogEvent`] is the last event of the log.
pub trait RunError: From<Error> {
    /// The `error` (or `interrupted`) event that ends the log.
    fn log_event(&self) -> LogEvent;
}

impl RunError for Error {
    fn log_event(&self) -> LogEvent {
        LogEvent::from_error(self)
    }
}

impl Prepared {
    /// The work of the run (its steps, samples, log size and memory).
    pub fn estimate(&self) -> Estimate {
        Estimate::new(&self.model, self.duration, self.dt, self.log_every)
    }

    /// Number of steps the run takes.
    pub fn n_steps(&self) -> u64 {
        crate::sim::n_steps(self.duration, self.dt)
    }

    /// Run: inputs from the schedule (or from `inputs`, which writes the absolute inputs held
    /// over each step), every sample to `observe` and to the log; `stop` (set from a signal
    /// handler, say) ends the run at the next step with [`Error::Interrupted`]. The log is
    /// finished whatever happens.
    pub fn execute<E: RunError>(
        mut self,
        inputs: Option<&mut InputSource<'_, E>>,
        observe: &mut dyn FnMut(&Sample) -> Result<(), E>,
        stop: Option<&AtomicBool>,
    ) -> Result<Outcome, E> {
        let mut logger = match &self.log {
            Some((p, info)) => Some(ThreadedLogger::new(
                McapLogger::create(p, &self.model, info)?,
                &self.model,
            )),
            None => None,
        };
        let (schedule, base) = (&self.schedule, self.base.clone());
        let mut from_schedule = |_: u64, s: &mut Simulator, u: &mut [f64]| -> Result<(), E> {
            schedule.apply(s.time(), &base, u);
            Ok(())
        };
        let source: &mut InputSource<'_, E> = match inputs {
            Some(i) => i,
            None => &mut from_schedule,
        };
        let mut guarded = |k: u64, s: &mut Simulator, u: &mut [f64]| -> Result<(), E> {
            if stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
                return Err(Error::Interrupted { time: s.time() }.into());
            }
            source(k, s, u)
        };
        let mut log_and_observe = |s: &Sample| -> Result<(), E> {
            if let Some(l) = logger.as_mut() {
                l.log(s)?;
            }
            observe(s)
        };
        let result = crate::sim::run_with(
            &mut self.simulator,
            self.duration,
            &self.base,
            self.log_every,
            &mut guarded,
            &mut log_and_observe,
        );
        if let Some(mut l) = logger {
            match &result {
                Ok(summary) => {
                    l.set_run_summary(summary)?;
                    l.finish()?;
                }
                // Finished after an error too, with the error as its last event: the steps up
                // to the failure stay readable. The run's error is the one reported.
                Err(e) => {
                    let _ = l.finish_with(Some(e.log_event()));
                }
            }
        }
        let summary = result?;
        Ok(Outcome {
            summary,
            state: self.simulator.state().to_vec(),
            outputs: self.simulator.outputs().to_vec(),
        })
    }
}
