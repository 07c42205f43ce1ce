//! A flutter analysis as the faces ask for it (`flexair flutter`, Python): method, speeds or
//! Mach numbers, an optional gain sweep, open or closed loop, a worst-case search over
//! parameter boxes and the verification by nonlinear simulation, with every rule of which
//! options go together (docs/flutter.md).
//!
//! Mach numbers are converted to true airspeed with the speed of sound at the analysis
//! altitude. The verification simulates at [`VERIFY_FACTORS`] times the onset (3 % below and
//! above) and logs each run to `PREFIX-below.mcap` and `PREFIX-above.mcap`.
//!
//! [`to_json`] is the report as `flexair flutter --json` prints it and as Python's
//! `Aircraft.flutter` returns it (one function, so the two faces give the same numbers).

use super::worst::{
    ParameterRange, VerifyRun, VerifySettings, WorstCase, verify, with_parameters, worst_case,
};
use super::{FlutterOptions, FlutterResult, SweepParameter, open_loop};
use crate::LoadedAircraft;
use crate::atmosphere::AtmosphereModel;
use crate::error::Error;
use crate::log::{LogEvent, LogInfo, McapLogger};
use crate::run::LogTarget;
use crate::spec::load::Format;
use std::path::PathBuf;

/// Factors on the onset of the verification runs, with their log tags.
pub const VERIFY_FACTORS: [(f64, &str); 2] = [(0.97, "below"), (1.03, "above")];

/// Analysis method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum Method {
    /// Eigenvalues of the linearized state-space model (RFA lag states).
    #[default]
    #[serde(rename = "ss")]
    StateSpace,
    /// p-k on the tabulated Q(ik) (clamped, open loop).
    #[serde(rename = "pk")]
    Pk,
    /// Both on the same clamped, open-loop airspeed sweep: the state-space result, with the
    /// p-k result beside it and a warning where they disagree by more than
    /// [`BOTH_TOLERANCE`].
    #[serde(rename = "both")]
    Both,
}

/// Relative difference of the flutter (or divergence) speeds and flutter frequencies of the two
/// methods above which `--method both` warns: 0.5 %.
pub const BOTH_TOLERANCE: f64 = 5e-3;

impl Method {
    /// Short name (`ss`, `pk`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::StateSpace => "ss",
            Method::Pk => "pk",
            Method::Both => "both",
        }
    }
}

/// The swept speeds.
#[derive(Debug, Clone, PartialEq)]
pub enum Speeds {
    /// True airspeeds (m/s).
    True(Vec<f64>),
    /// Mach numbers (converted at the analysis altitude).
    Mach(Vec<f64>),
}

impl Speeds {
    /// True airspeeds (m/s) at `altitude` (m).
    pub fn airspeeds(&self, altitude: f64) -> Vec<f64> {
        self.airspeeds_in(altitude, &AtmosphereModel::default())
    }

    /// True airspeeds (m/s) at `altitude` (m) in the atmosphere `atm`.
    pub fn airspeeds_in(&self, altitude: f64, atm: &AtmosphereModel) -> Vec<f64> {
        match self {
            Speeds::True(v) => v.clone(),
            Speeds::Mach(m) => {
                let a = atm.at_geometric(altitude).speed_of_sound;
                m.iter().map(|m| m * a).collect()
            }
        }
    }
}

/// The verification runs and their logs.
#[derive(Debug, Clone, Default)]
pub struct Verify {
    /// Settings of the runs.
    pub settings: VerifySettings,
    /// Log prefix and provenance (no logs when None).
    pub logs: Option<(String, LogTarget)>,
}

/// A flutter analysis (module docs).
#[derive(Debug, Clone)]
pub struct FlutterJob {
    /// Method.
    pub method: Method,
    /// Speeds (a single one for a gain sweep).
    pub speeds: Speeds,
    /// Sweep the gain of this control law over these values at the single speed instead.
    pub gain_sweep: Option<(String, Vec<f64>)>,
    /// Without the control laws.
    pub open_loop: bool,
    /// Options (altitude, clamped, tolerance, threads, eigensolver). p-k is always clamped.
    pub options: FlutterOptions,
    /// Uncertain parameter ranges of a worst-case search (empty: none).
    pub worst_case: Vec<ParameterRange>,
    /// Verification by nonlinear simulation.
    pub verify: Option<Verify>,
}

/// The results of a [`FlutterJob`].
#[derive(Debug, Clone)]
pub struct FlutterReport {
    /// The sweep.
    pub result: FlutterResult,
    /// The worst case, when searched.
    pub worst: Option<WorstCase>,
    /// The verification runs.
    pub verify: Vec<VerifyRun>,
    /// The verification logs written.
    pub logs: Vec<PathBuf>,
    /// `open` or `closed` loop.
    pub loop_kind: &'static str,
    /// The method's short name.
    pub method: &'static str,
    /// A title for plots: aircraft, method, clamped or free-free, loop.
    pub title: String,
    /// The options as used (p-k forces clamped).
    pub options: FlutterOptions,
    /// The p-k result of `--method both`.
    pub pk: Option<FlutterResult>,
}

fn refuse(what: &str, why: &str) -> Error {
    Error::invalid(what, why)
}

/// The `--method` flag as given, for refusals.
fn method_flag(job: &FlutterJob) -> String {
    format!("--method {}", job.method.name())
}

/// Check which options go together; returns the sweep parameter and its values.
fn plan(
    a: &LoadedAircraft,
    job: &FlutterJob,
    speeds: &[f64],
) -> Result<(SweepParameter, Vec<f64>), Error> {
    let pk = job.method != Method::StateSpace;
    let (parameter, values) = match &job.gain_sweep {
        Some((law, gains)) => {
            if speeds.len() != 1 {
                return Err(Error::invalid(
                    "--gain-sweep",
                    format!(
                        "a gain sweep runs at one airspeed: give --speeds V (or --mach M), not a range of {} speeds",
                        speeds.len()
                    ),
                ));
            }
            if job.open_loop {
                return Err(refuse(
                    "--gain-sweep",
                    "a gain sweep needs the control laws (drop --open-loop)",
                ));
            }
            let p = SweepParameter::Gain {
                law: law.clone(),
                airspeed: speeds[0],
            };
            (p, gains.clone())
        }
        None => (SweepParameter::Airspeed, speeds.to_vec()),
    };
    let airspeed_sweep = matches!(parameter, SweepParameter::Airspeed);
    if pk && !airspeed_sweep {
        return Err(refuse(
            &method_flag(job),
            "p-k sweeps the airspeed only (no gain sweep)",
        ));
    }
    if pk && !job.open_loop && !a.model.control_laws.is_empty() {
        return Err(refuse(
            &method_flag(job),
            "p-k analyses the open-loop clamped structure; add --open-loop (control laws are not part of Q(ik))",
        ));
    }
    if !job.worst_case.is_empty() && (pk || !airspeed_sweep) {
        return Err(refuse(
            "--worst-case",
            "the worst-case search runs state-space airspeed sweeps (--method ss, no --gain-sweep)",
        ));
    }
    if let Some(v) = &job.verify {
        if pk {
            return Err(refuse("--verify", "needs --method ss"));
        }
        let dt = v.settings.dt;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidSetting {
                field: "verify dt".into(),
                message: format!("expected a positive step, found {dt}"),
            });
        }
    }
    Ok((parameter, values))
}

/// Run the analysis (module docs). Nothing is written before all options are checked.
pub fn run(aircraft: &LoadedAircraft, job: &FlutterJob) -> Result<FlutterReport, Error> {
    let loaded = if job.open_loop {
        open_loop(aircraft)?
    } else {
        aircraft.clone()
    };
    let loop_kind = if job.open_loop || loaded.model.control_laws.is_empty() {
        "open"
    } else {
        "closed"
    };
    let mut opts = job.options.clone();
    opts.clamped |= job.method != Method::StateSpace || loaded.model.clamped;
    let speeds = job
        .speeds
        .airspeeds_in(opts.altitude, &opts.environment.atmosphere);
    let (parameter, values) = plan(&loaded, job, &speeds)?;
    let mut pk = None;
    let mut result = match job.method {
        Method::Pk => super::pk::sweep(&loaded, &values, &opts)?,
        Method::StateSpace => super::sweep(&loaded, &parameter, &values, &opts)?,
        Method::Both => {
            let ss = super::sweep(&loaded, &parameter, &values, &opts)?;
            let p = super::pk::sweep(&loaded, &values, &opts)?;
            let mut ss = ss;
            ss.warnings.extend(disagreements(&ss, &p));
            pk = Some(p);
            ss
        }
    };
    if job.method != Method::Pk {
        // What the model build did (a GAF fitted on load) comes first.
        result
            .warnings
            .splice(0..0, loaded.model.notes.iter().cloned());
    }
    let title = format!(
        "{} ({}, {}, {loop_kind} loop)",
        loaded.model.name,
        job.method.name(),
        if opts.clamped { "clamped" } else { "free-free" }
    );
    let worst = if job.worst_case.is_empty() {
        None
    } else {
        Some(worst_case(&loaded, &job.worst_case, &values, &opts)?)
    };
    let (verify, logs) = match &job.verify {
        Some(v) => verify_runs(&loaded, &result, worst.as_ref(), v, &opts)?,
        None => (vec![], vec![]),
    };
    Ok(FlutterReport {
        result,
        worst,
        verify,
        logs,
        loop_kind,
        method: job.method.name(),
        title,
        options: opts,
        pk,
    })
}

/// Where the state-space and p-k results of one sweep disagree beyond [`BOTH_TOLERANCE`]:
/// flutter speed and frequency, divergence speed, or an onset only one of them finds.
fn disagreements(ss: &FlutterResult, pk: &FlutterResult) -> Vec<String> {
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
    let mut out = Vec::new();
    for (what, a, b) in [
        ("flutter", ss.flutter(), pk.flutter()),
        ("divergence", ss.divergence(), pk.divergence()),
    ] {
        match (a, b) {
            (Some(a), Some(b)) => {
                let dv = rel(a.airspeed, b.airspeed);
                let df = if what == "flutter" {
                    rel(a.frequency_hz, b.frequency_hz)
                } else {
                    0.0
                };
                if dv > BOTH_TOLERANCE || df > BOTH_TOLERANCE {
                    out.push(format!(
                        "state space and p-k disagree on {what}: {:.4} m/s, {:.4} Hz (state \
                         space) against {:.4} m/s, {:.4} Hz (p-k): {:.2} % in speed, {:.2} % in \
                         frequency, more than {} % (check the RFA fit: `flexair fit-aero`)",
                        a.airspeed,
                        a.frequency_hz,
                        b.airspeed,
                        b.frequency_hz,
                        100.0 * dv,
                        100.0 * df,
                        100.0 * BOTH_TOLERANCE
                    ));
                }
            }
            (Some(a), None) => out.push(format!(
                "state space finds {what} at {:.4} m/s, p-k none in the sweep",
                a.airspeed
            )),
            (None, Some(b)) => out.push(format!(
                "p-k finds {what} at {:.4} m/s, state space none in the sweep",
                b.airspeed
            )),
            (None, None) => {}
        }
    }
    out
}

/// The verification runs below and above the (worst-case) onset.
fn verify_runs(
    loaded: &LoadedAircraft,
    result: &FlutterResult,
    worst: Option<&WorstCase>,
    v: &Verify,
    opts: &FlutterOptions,
) -> Result<(Vec<VerifyRun>, Vec<PathBuf>), Error> {
    let (target, res) = match worst {
        Some(w) => {
            let vals: Vec<_> = w
                .ranges
                .iter()
                .zip(&w.worst.values)
                .map(|(r, &x)| (r.parameter.clone(), x))
                .collect();
            (with_parameters(loaded, &vals)?, &w.result)
        }
        None => (loaded.clone(), result),
    };
    let inst = res
        .flutter()
        .ok_or_else(|| refuse("--verify", "no flutter onset in the sweep range to verify"))?;
    let mut runs = Vec::new();
    let mut logs = Vec::new();
    for (factor, tag) in VERIFY_FACTORS {
        let mut logger = match &v.logs {
            Some((prefix, t)) => {
                let path = PathBuf::from(format!("{prefix}-{tag}.mcap"));
                let info = log_info(&target, t, &v.settings, tag);
                logs.push(path.clone());
                Some(McapLogger::create(&path, &target.model, &info)?)
            }
            None => None,
        };
        let r = verify(
            &target,
            &res.parameter,
            inst,
            factor,
            opts,
            &v.settings,
            &mut |s| logger.as_mut().map_or(Ok(()), |l| l.log(s)),
        );
        if let Some(mut l) = logger {
            match &r {
                Ok(r) => {
                    l.set_metadata("verify", serde_json::to_string(r).unwrap_or_default());
                    l.finish()?;
                }
                // Finished after an error too, with the error as its last event: the steps up
                // to the failure stay readable. The run's error is the one reported.
                Err(e) => {
                    let _ = l.finish_with(Some(LogEvent::from_error(e)));
                }
            }
        }
        runs.push(r?);
    }
    Ok((runs, logs))
}

/// The metadata of a verification log.
fn log_info(a: &LoadedAircraft, t: &LogTarget, s: &VerifySettings, tag: &str) -> LogInfo {
    let mut info = LogInfo {
        aircraft_name: t.attachment_name.clone(),
        aircraft_text: a.source.source.clone(),
        aircraft_media_type: match a.source.format {
            Format::Toml => "application/toml".into(),
            Format::Yaml => "application/yaml".into(),
        },
        external: a.source.external.clone(),
        ..Default::default()
    };
    let md = &mut info.metadata;
    md.insert("solver".into(), s.solver.clone());
    md.insert("dt_s".into(), s.dt.to_string());
    md.insert("flutter_verify".into(), tag.into());
    md.insert("command_line".into(), t.command_line.clone());
    md.insert("aircraft_file".into(), t.aircraft_file.clone());
    crate::run::record_parameters(a, md);
    info
}

/// A number for people (the CLI's messages): at most 10 significant digits, so that rounding
/// noise does not show (`3.5000000000000004` prints as `3.5`); exponent notation below 1e-4
/// and from 1e10; a negative zero prints as `0`.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".into();
    }
    let rounded: f64 = format!("{x:.9e}").parse().unwrap_or(x);
    let a = rounded.abs();
    if (1e-4..1e10).contains(&a) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

/// The sweep points with every tracked mode's frequency, damping ratio and eigenvalue.
fn sweep_json(r: &FlutterResult) -> serde_json::Value {
    let gain = matches!(r.parameter, SweepParameter::Gain { .. });
    let pts: Vec<serde_json::Value> = r
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let modes: Vec<serde_json::Value> = r
                .modes
                .iter()
                .map(|m| {
                    serde_json::json!({
                        "mode": m.name,
                        "frequency_hz": m.frequency_hz(i),
                        "damping_ratio": m.damping_ratio(i),
                        "re": m.values[i].0,
                        "im": m.values[i].1,
                    })
                })
                .collect();
            let mut o = serde_json::json!({
                "airspeed_m_s": p.airspeed,
                "mach": p.mach,
                "qbar_pa": p.qbar,
                "modes": modes,
            });
            if gain {
                o["gain"] = serde_json::json!(p.parameter);
            }
            o
        })
        .collect();
    serde_json::json!(pts)
}

/// One sentence: the flutter and divergence onsets (or none in the range), the configuration
/// and the modes unstable from the first point.
pub fn describe(r: &FlutterResult, loop_name: &str) -> String {
    let (lo, hi) = r.range();
    let (lo, hi) = (num(lo), num(hi));
    let what = match &r.parameter {
        SweepParameter::Airspeed => format!("between {lo} and {hi} m/s"),
        SweepParameter::Gain { law, airspeed } => {
            format!(
                "for gains of `{law}` between {lo} and {hi} at {} m/s",
                num(*airspeed)
            )
        }
    };
    let cfg = format!(
        "{}, {loop_name} loop, altitude {} m",
        if r.clamped { "clamped" } else { "free-free" },
        num(r.altitude)
    );
    let unit = if matches!(r.parameter, SweepParameter::Gain { .. }) {
        ""
    } else {
        " m/s"
    };
    let mut parts = Vec::new();
    match r.flutter() {
        Some(f) => parts.push(format!(
            "flutter at {:.4}{unit} ({:.4} Hz, `{}`)",
            f.parameter, f.frequency_hz, f.mode
        )),
        None => parts.push(format!("no flutter {what}")),
    }
    match r.divergence() {
        Some(d) => parts.push(format!(
            "divergence at {:.4}{unit} (`{}`)",
            d.parameter, d.mode
        )),
        None => parts.push(format!("no divergence {what}")),
    }
    let mut m = format!("{} ({cfg})", parts.join("; "));
    if !r.unstable_at_start.is_empty() {
        m.push_str(&format!(
            "; unstable from the first point (not searched): {}",
            r.unstable_at_start.join(", ")
        ));
    }
    m
}

/// One sweep's result (`file` is the aircraft file named in it).
fn result_json(file: &str, r: &FlutterResult, loop_name: &str, method: &str) -> serde_json::Value {
    let f = r.flutter();
    let d = r.divergence();
    let gain = matches!(r.parameter, SweepParameter::Gain { .. });
    let mut j = serde_json::json!({
        "file": file,
        "method": method,
        "clamped": r.clamped,
        "loop": loop_name,
        "altitude_m": r.altitude,
        "parameter": r.parameter,
        "tolerance": r.tolerance,
        "flutter_speed": f.map(|i| i.airspeed),
        "flutter_mach": f.map(|i| i.mach),
        "flutter_frequency_hz": f.map(|i| i.frequency_hz),
        "mode": f.map(|i| i.mode.clone()),
        "dominant_mode": f.and_then(|i| i.dominant_mode.clone()),
        "divergence_speed": d.map(|i| i.airspeed),
        "divergence_mode": d.map(|i| i.mode.clone()),
        "message": describe(r, loop_name),
        "instabilities": r.instabilities,
        "unstable_at_start": r.unstable_at_start,
        "warnings": r.warnings,
        "skipped": r.skipped,
        "eigensolver": r.eigensolver,
        "sweep": sweep_json(r),
    });
    if gain {
        j["flutter_gain"] = serde_json::json!(f.map(|i| i.parameter));
        j["divergence_gain"] = serde_json::json!(d.map(|i| i.parameter));
    }
    j
}

/// The report as `flexair flutter --json` prints it (docs/flutter.md): the sweep's result,
/// with `worst_case` when searched, `verify` when verified and `pk` for `--method both`.
/// `file` is the aircraft file named in it.
pub fn to_json(report: &FlutterReport, file: &str) -> serde_json::Value {
    let loop_name = report.loop_kind;
    let mut j = result_json(file, &report.result, loop_name, report.method);
    if let Some(w) = &report.worst {
        j["worst_case"] = serde_json::json!({
            "parameters": w.parameters,
            "ranges": w.ranges,
            "vertices": w.vertices,
            "refinement": w.refinement,
            "worst": w.worst,
            "evaluations": w.evaluations,
        });
    }
    if !report.verify.is_empty() {
        j["verify"] = serde_json::json!(report.verify);
    }
    if let Some(pk) = &report.pk {
        j["pk"] = result_json(file, pk, loop_name, "pk");
    }
    j
}

/// Parse `START:STOP:STEP` (inclusive of STOP within 1e-9 of a step, at most 100000 points)
/// or a single number; errors name `what` (a flag or argument) and the text.
pub fn parse_range(what: &str, s: &str) -> Result<Vec<f64>, Error> {
    let bad = |m: String| Error::invalid(format!("{what} `{s}`"), m);
    let nums: Vec<f64> = s
        .split(':')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("`{t}` is not a finite number")))
        })
        .collect::<Result<_, _>>()?;
    match nums.as_slice() {
        [v] => Ok(vec![*v]),
        [a, b, st] => {
            if !(*st > 0.0) {
                return Err(bad(format!("STEP must be positive, found {st}")));
            }
            if !(b >= a) {
                return Err(bad(format!("STOP must be >= START, found {b} < {a}")));
            }
            let n = ((b - a) / st + 1e-9).floor() as usize + 1;
            if n > 100_000 {
                return Err(bad(format!("{n} points; at most 100000")));
            }
            Ok((0..n).map(|i| a + i as f64 * st).collect())
        }
        _ => Err(bad("expected START:STOP:STEP or a single value".into())),
    }
}
