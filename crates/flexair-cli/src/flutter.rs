//! `flexair flutter`: flutter and aeroservoelastic stability sweeps (docs/flutter.md).

use crate::output::num;
use clap::Args;
use flexair_core::Error;
use flexair_core::flutter::job::{FlutterJob, Method as JobMethod, Speeds, Verify, describe};
use flexair_core::flutter::worst::{ParameterRange, VerifySettings};
use flexair_core::flutter::{
    self, FlutterOptions, FlutterResult, InstabilityKind, SweepParameter, plots,
};
use flexair_core::run::LogTarget;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Eigenvalues of the linearized state-space model (RFA lag states).
    Ss,
    /// p-k on the tabulated Q(ik) (clamped).
    Pk,
    /// Both on the same clamped open-loop sweep: the state-space result, the p-k result beside
    /// it, and a warning where they differ by more than 0.5 %.
    Both,
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("sweep").required(true).args(["speeds", "mach"])))]
pub struct FlutterArgs {
    /// Aircraft file.
    pub file: PathBuf,
    #[command(flatten)]
    pub set: crate::setflags::SetFlags,
    /// Geometric altitude (m).
    #[arg(long, allow_negative_numbers = true)]
    pub altitude: f64,
    /// Scenario file: its environment (atmosphere, gravity, constant wind) is used; its gusts
    /// and turbulence are disturbances held at zero.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// True airspeeds START:STOP:STEP (m/s), or one airspeed (this or --mach).
    #[arg(long)]
    pub speeds: Option<String>,
    /// Mach numbers START:STOP:STEP (converted to true airspeed at the altitude), or one (this
    /// or --speeds).
    #[arg(long)]
    pub mach: Option<String>,
    /// Clamped: rigid-body states held (no trim; level state at each speed).
    #[arg(long)]
    pub clamped: bool,
    /// With the file's control laws (default).
    #[arg(long, conflicts_with = "open_loop")]
    pub closed_loop: bool,
    /// Without the control laws.
    #[arg(long)]
    pub open_loop: bool,
    /// Method.
    #[arg(long, value_enum, default_value_t = Method::Ss)]
    pub method: Method,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the V-g / V-f diagram (an .svg file).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write the root locus (an .svg file).
    #[arg(long)]
    pub root_locus: Option<PathBuf>,
    /// Sweep the gain of `--law` START:STOP:STEP at the (single) speed instead of the speed.
    #[arg(long, requires = "law")]
    pub gain_sweep: Option<String>,
    /// Control law of `--gain-sweep`.
    #[arg(long)]
    pub law: Option<String>,
    /// Uncertain parameter ranges: mode:NAME:frequency_hz=LO:HI, mode:NAME:damping_ratio=LO:HI,
    /// law:NAME:gain=LO:HI (repeatable).
    #[arg(long, num_args = 1..)]
    pub worst_case: Vec<String>,
    /// Simulate at 0.97 and 1.03 times the (worst-case) onset and compare the growth rate with
    /// the prediction; writes PREFIX-below.mcap and PREFIX-above.mcap.
    #[arg(long)]
    pub verify: bool,
    /// File prefix of the --verify logs.
    #[arg(long, default_value = "flutter-verify")]
    pub verify_prefix: String,
    /// Integration step of --verify (s).
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    pub verify_dt: f64,
    /// Relative tolerance of the onset bisection.
    #[arg(long, default_value_t = flutter::DEFAULT_TOLERANCE, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Eigensolver of the state-space method: auto (decoupled for systems with lag states and
    /// at least 100 analysed states, else dense), dense, or decoupled (spectral decoupling of
    /// the aerodynamic-lag states, with a dense fallback where it does not converge).
    #[arg(long, default_value = "auto")]
    pub eigensolver: flutter::Eigensolver,
    /// Fail when a sweep point cannot be trimmed (default: skip it, list it under `skipped`
    /// and analyse the rest).
    #[arg(long)]
    pub strict: bool,
}

/// Parse `START:STOP:STEP` (inclusive of STOP within 1e-9 of a step) or a single number
/// ([`flexair_core::flutter::job::parse_range`]).
pub fn parse_range(flag: &str, s: &str) -> Result<Vec<f64>, Error> {
    flexair_core::flutter::job::parse_range(&format!("--{flag}"), s)
}

/// Check every file the command will write before any work: the plots (.svg) and the
/// verification logs, none of them the aircraft file or another of them; and the work of the
/// verification runs.
fn check_outputs(a: &FlutterArgs) -> Result<(), Error> {
    let aircraft = (a.file.as_path(), "the aircraft file");
    if let Some(p) = &a.plot {
        crate::output::check_file("--plot", p, &["svg"], &[aircraft])?;
    }
    if let Some(p) = &a.root_locus {
        let mut protected = vec![aircraft];
        if let Some(plot) = &a.plot {
            protected.push((plot.as_path(), "the --plot file"));
        }
        crate::output::check_file("--root-locus", p, &["svg"], &protected)?;
    }
    if a.verify {
        // A verification run lasts at most 120 s (docs/flutter.md, section 5).
        let steps = 120.0 / a.verify_dt;
        let limit = flexair_core::run::MAX_STEPS as f64;
        if a.verify_dt > 0.0 && steps > limit {
            return Err(Error::invalid(
                "--verify-dt",
                format!(
                    "a verification run of up to 120 s at dt {} s would take up to {steps:.2e} steps, more than the limit of {limit:.0}; take a longer step",
                    num(a.verify_dt)
                ),
            ));
        }
        for log in verify_logs(&a.verify_prefix) {
            flexair_core::run::check_output("--verify-prefix", &log, &[aircraft])?;
        }
    }
    Ok(())
}

/// The two logs of `--verify`.
fn verify_logs(prefix: &str) -> [PathBuf; 2] {
    [
        PathBuf::from(format!("{prefix}-below.mcap")),
        PathBuf::from(format!("{prefix}-above.mcap")),
    ]
}

fn print_result(r: &FlutterResult, loop_name: &str, method: &str) -> Result<(), Error> {
    let gain = matches!(r.parameter, SweepParameter::Gain { .. });
    let (lo, hi) = r.range();
    say!(
        "flexair flutter ({method}, {}, {loop_name} loop): altitude {} m, {} points from {lo:.4} to {hi:.4}{}, {} analysed states, tolerance {}",
        if r.clamped { "clamped" } else { "free-free" },
        num(r.altitude),
        r.points.len(),
        if gain { "" } else { " m/s" },
        r.states.len(),
        num(r.tolerance)
    );
    for w in &r.warnings {
        say!("warning: {w}");
    }
    let e = r.eigensolver;
    if e.decoupled_points > 0 {
        say!(
            "eigenvalues: {} points by decoupling the lag states, {} dense",
            e.decoupled_points,
            e.dense_points
        );
    }
    let line = |label: &str, i: Option<&flutter::Instability>| -> Result<(), Error> {
        match i {
            Some(i) => {
                let at = if gain {
                    format!("gain {:.6} (at {:.3} m/s)", i.parameter, i.airspeed)
                } else {
                    format!(
                        "{:.3} m/s (Mach {:.4}, qbar {:.1} Pa)",
                        i.airspeed, i.mach, i.qbar
                    )
                };
                let f = if i.kind == InstabilityKind::Flutter {
                    format!(", {:.4} Hz", i.frequency_hz)
                } else {
                    String::new()
                };
                say!(
                    "{label}: {at}{f}, mode `{}`{}",
                    i.mode,
                    i.dominant_mode
                        .as_ref()
                        .map(|d| format!(" (dominant elastic mode {d})"))
                        .unwrap_or_default()
                );
            }
            None => say!("{label}: none"),
        }
        Ok(())
    };
    line("flutter", r.flutter())?;
    line("divergence", r.divergence())?;
    say!("{}", describe(r, loop_name));
    if !r.instabilities.is_empty() {
        say!("all onsets:");
        for i in &r.instabilities {
            say!(
                "  {:>10} at {:>12.5}  {:>8.4} Hz  {}{}  (bracket {:.6}..{:.6}, {} bisections)",
                match i.kind {
                    InstabilityKind::Flutter => "flutter",
                    InstabilityKind::Divergence => "divergence",
                },
                i.parameter,
                i.frequency_hz,
                i.mode,
                if i.flight_mechanics {
                    " [flight mechanics]"
                } else {
                    ""
                },
                i.bracket.0,
                i.bracket.1,
                i.bisections
            );
        }
    }
    // Least-damped oscillatory tracks.
    let mut rows: Vec<(f64, usize, usize)> = r
        .modes
        .iter()
        .enumerate()
        .filter(|(_, m)| m.values.iter().any(|v| v.1 != 0.0))
        .map(|(t, m)| {
            let (i, z) = (0..m.values.len())
                .map(|i| (i, m.damping_ratio(i)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((0, 0.0));
            (z, t, i)
        })
        .collect();
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    say!("least-damped oscillatory modes (minimum damping ratio over the sweep):");
    for &(z, t, i) in rows.iter().take(12) {
        let m = &r.modes[t];
        say!(
            "  {:>9.5} at {:>10.4}  {:>8.4} Hz   {}",
            z,
            r.points[i].parameter,
            m.frequency_hz(i),
            m.name
        );
    }
    Ok(())
}

/// The analysis the flags ask for.
fn job(a: &FlutterArgs) -> Result<FlutterJob, Error> {
    let speeds = match (&a.speeds, &a.mach) {
        (Some(s), _) => Speeds::True(parse_range("speeds", s)?),
        (_, Some(m)) => Speeds::Mach(parse_range("mach", m)?),
        _ => return Err(Error::invalid("--speeds", "give --speeds or --mach")),
    };
    let gain_sweep = match (&a.gain_sweep, &a.law) {
        (Some(g), Some(law)) => Some((law.clone(), parse_range("gain-sweep", g)?)),
        _ => None,
    };
    let verify = a.verify.then(|| Verify {
        settings: VerifySettings {
            dt: a.verify_dt,
            ..Default::default()
        },
        logs: Some((
            a.verify_prefix.clone(),
            LogTarget {
                path: PathBuf::new(),
                command_line: std::env::args().collect::<Vec<_>>().join(" "),
                aircraft_file: a.file.display().to_string(),
                attachment_name: a
                    .file
                    .file_name()
                    .map(|s| s.to_string_lossy().to_string())
                    .unwrap_or_default(),
            },
        )),
    });
    Ok(FlutterJob {
        method: match a.method {
            Method::Ss => JobMethod::StateSpace,
            Method::Pk => JobMethod::Pk,
            Method::Both => JobMethod::Both,
        },
        speeds,
        gain_sweep,
        open_loop: a.open_loop,
        options: FlutterOptions {
            altitude: a.altitude,
            clamped: a.clamped,
            tolerance: a.tolerance,
            threads: a.threads,
            eigensolver: a.eigensolver,
            strict: a.strict,
            environment: crate::scenario::steady_environment(a.scenario.as_deref())?,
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

pub fn run(a: FlutterArgs) -> Result<(), Error> {
    check_outputs(&a)?;
    let file = a.set.load(&a.file)?;
    let report = flexair_core::flutter::job::run(&file, &job(&a)?)?;
    let (result, loop_name, method) = (&report.result, report.loop_kind, report.method);
    if let Some(p) = &a.plot {
        crate::output::write(p, &plots::vg_vf(result, &report.title))?;
    }
    if let Some(p) = &a.root_locus {
        crate::output::write(p, &plots::root_locus(result, &report.title))?;
    }
    let (worst, runs) = (report.worst.clone(), report.verify.clone());
    if a.json {
        let j = flexair_core::flutter::job::to_json(&report, &a.file.display().to_string());
        say!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
        return Ok(());
    }
    print_result(result, loop_name, method)?;
    if let Some(pk) = &report.pk {
        say!("p-k on the same sweep:");
        print_result(pk, loop_name, "pk")?;
    }
    if let Some(w) = &worst {
        say!(
            "worst case over {} parameters ({} sweeps: {} vertices, {} refinement steps):",
            w.parameters.len(),
            w.evaluations,
            w.vertices.len(),
            w.refinement.len()
        );
        for (p, v) in w.parameters.iter().zip(&w.worst.values) {
            say!("  {p} = {}", num(*v));
        }
        match w.worst.flutter_speed {
            Some(v) => say!(
                "  lowest flutter speed {:.3} m/s, {:.4} Hz, mode `{}`",
                v,
                w.worst.frequency_hz.unwrap_or(f64::NAN),
                w.worst.mode.as_deref().unwrap_or("-")
            ),
            None => say!("  no flutter in the sweep range anywhere in the box"),
        }
    }
    for r in &runs {
        say!(
            "verify at {:.2} x onset ({:.3} m/s): measured sigma {:+.5} 1/s ({:.4} Hz) vs predicted Re {:+.5} 1/s ({:.4} Hz), relative error {:.1e}, signal {}, {:.1} s, {} extrema",
            r.factor,
            r.airspeed,
            r.measured_sigma,
            r.measured_frequency_hz,
            r.predicted.0,
            r.predicted.1.abs() / (2.0 * std::f64::consts::PI),
            r.relative_error,
            r.signal,
            r.duration,
            r.extrema
        );
    }
    if a.verify {
        let [below, above] = verify_logs(&a.verify_prefix);
        say!("logs: {}, {}", below.display(), above.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_range;

    #[test]
    fn ranges() {
        assert_eq!(
            parse_range("s", "100:120:10").unwrap(),
            vec![100.0, 110.0, 120.0]
        );
        assert_eq!(parse_range("s", "0.1:0.3:0.1").unwrap().len(), 3);
        assert_eq!(parse_range("s", "240").unwrap(), vec![240.0]);
        assert!(parse_range("s", "1:0:1").is_err());
        assert!(parse_range("s", "1:2:0").is_err());
        assert!(parse_range("s", "a:2:1").is_err());
    }
}
