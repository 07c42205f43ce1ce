//! `flexair simulate`.

use clap::Args;
use flexair_core::Error;
use flexair_core::model::out;
use flexair_core::run::{LogTarget, SimulationJob, Start};
use flexair_core::sim::scenario::ScenarioSpec;
use flexair_core::sim::schedule::parse_cli_signal;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Aircraft file (.toml, .yaml or .yml).
    pub file: PathBuf,
    #[command(flatten)]
    pub set: crate::setflags::SetFlags,
    /// Scenario file (duration, step, solver, inputs, environment: atmosphere, gravity, wind,
    /// gusts, turbulence); flags override it.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Simulated time (s). Default 10, or the scenario's.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Step and output interval (s). Default 0.001, or the scenario's.
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Integrator: rk4 (default), dopri5, radau5a, ...; `--solver help` lists them all with a
    /// line each.
    #[arg(long)]
    pub solver: Option<String>,
    /// Relative tolerance of adaptive solvers.
    #[arg(long, allow_negative_numbers = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of adaptive solvers.
    #[arg(long, allow_negative_numbers = true)]
    pub atol: Option<f64>,
    /// Write an MCAP log here (as NAME.partial while the run goes, renamed to NAME when it ends,
    /// also after an error or an interruption).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Log (and sample outputs for the summary) every N-th step (at least 1).
    #[arg(long)]
    pub log_every: Option<usize>,
    /// Input signal INPUT:KIND[:key=value,...], e.g.
    /// `elevator:doublet:start_s=1,duration_s=2,amplitude_deg=1` (repeatable; kinds: step,
    /// doublet, ramp, sine, chirp, table; table lists as time_s=0;1;2,values=0;0.1;0).
    #[arg(long = "input")]
    pub inputs: Vec<String>,
    /// Constant wind in NED, m/s: N,E,D.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub wind: Option<Vec<f64>>,
    /// Start from a trimmed condition (targets below; speed and altitude default to the file's
    /// initial condition). Any trim target (--airspeed, --altitude, --gamma-deg, ...) implies it.
    #[arg(long)]
    pub trim: bool,
    #[command(flatten)]
    pub target: crate::trimflags::TrimFlags,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run even beyond the work limits (10^8 steps, a log estimated above 2 GB; docs/physics.md,
    /// *Work limits*).
    #[arg(long)]
    pub force: bool,
}

/// The solvers with a line each (`--solver help`), in the order of
/// [`flexair_core::integrate::SOLVER_NAMES`].
pub const SOLVERS: [(&str, &str); 10] = [
    ("euler", "explicit Euler, fixed step, order 1"),
    ("heun", "Heun (explicit trapezoidal), fixed step, order 2"),
    (
        "rk4",
        "classical Runge-Kutta, fixed step, order 4 (the default)",
    ),
    ("beuler", "backward Euler, implicit, L-stable, order 1"),
    (
        "trapezoidal",
        "trapezoidal rule, implicit, A-stable, order 2",
    ),
    (
        "bdf2",
        "BDF2, implicit multistep (backward-Euler start), order 2",
    ),
    (
        "sdirk",
        "Alexander's 3-stage SDIRK, implicit, L-stable, order 3",
    ),
    (
        "radau5",
        "Radau IIA (3 stages), implicit, fixed step, L-stable, order 5",
    ),
    (
        "dopri5",
        "Dormand-Prince 5(4), explicit, step control (--rtol, --atol) within each --dt",
    ),
    (
        "radau5a",
        "Radau IIA with error estimate and step control (--rtol, --atol), implicit, order 5",
    ),
];

/// `simulate --solver help` (or `--solver=help`) on the command line.
pub fn solver_help_requested(argv: &[std::ffi::OsString]) -> bool {
    let args: Vec<String> = argv
        .iter()
        .skip(1)
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    args.first().is_some_and(|c| c == "simulate")
        && (args
            .windows(2)
            .any(|w| w[0] == "--solver" && w[1] == "help")
            || args.iter().any(|a| a == "--solver=help"))
}

/// The list of `--solver help`.
pub fn print_solvers() -> Result<(), Error> {
    say!(
        "solvers (--solver NAME; --dt is the step of fixed-step solvers and the output interval of adaptive ones):"
    );
    for (name, line) in SOLVERS {
        say!("  {name:<12} {line}");
    }
    Ok(())
}

/// The job of the flags: the scenario's settings with the flags over them.
fn job(a: &SimulateArgs) -> Result<SimulationJob, Error> {
    let scenario = match &a.scenario {
        Some(p) => flexair_core::sim::scenario::read(p)?.spec,
        None => ScenarioSpec::default(),
    };
    let wind_n = match &a.wind {
        Some(w) if w.len() == 3 => Some([w[0], w[1], w[2]]),
        Some(w) => {
            return Err(Error::invalid(
                "--wind",
                format!("expected three components N,E,D in m/s, found {}", w.len()),
            ));
        }
        None => None,
    };
    let inputs = a
        .inputs
        .iter()
        .map(|s| parse_cli_signal(s))
        .collect::<Result<_, _>>()?;
    let start = if a.trim || a.target.any() {
        Start::Trim(a.target.targets())
    } else {
        Start::Initial
    };
    let log = a.log.as_ref().map(|p| LogTarget {
        path: p.clone(),
        command_line: std::env::args().collect::<Vec<_>>().join(" "),
        aircraft_file: a.file.display().to_string(),
        attachment_name: a
            .file
            .file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default(),
    });
    Ok(SimulationJob {
        scenario,
        duration: a.duration,
        dt: a.dt,
        solver: a.solver.clone(),
        rtol: a.rtol,
        atol: a.atol,
        log_every: a.log_every,
        inputs,
        wind_n,
        start,
        log,
        force: a.force,
        in_memory: false,
    })
}

pub fn run(a: SimulateArgs) -> Result<(), Error> {
    if a.solver.as_deref() == Some("help") {
        return print_solvers();
    }
    let loaded = a.set.load(&a.file)?;
    let model = loaded.model.clone();
    let prepared = flexair_core::run::prepare(&loaded, &job(&a)?)?;
    if let Some(op) = &prepared.trim
        && !a.quiet
        && !a.json
    {
        say!(
            "trimmed in {} iterations (residual {:.1e}): alpha {:.3} deg, theta {:.3} deg",
            op.iterations,
            op.residual_norm,
            op.y[out::ALPHA].to_degrees(),
            op.y[out::THETA].to_degrees()
        );
    }
    let (solver, dt, log_every) = (prepared.solver.clone(), prepared.dt, prepared.log_every);
    let n_steps = prepared.n_steps();
    let bar = if !a.quiet && n_steps >= 20_000 {
        let b = ProgressBar::new(n_steps);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {elapsed} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let mut k = 0u64;
    let outcome = prepared.execute::<Error>(
        None,
        &mut |_| {
            k += log_every as u64;
            if let Some(b) = &bar
                && k % 1000 < log_every as u64
            {
                b.set_position(k.min(n_steps));
            }
            Ok(())
        },
        Some(crate::signals::stop_flag()),
    );
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let outcome = outcome?;
    let summary = outcome.summary;
    let y = &outcome.outputs;
    if a.json {
        let mut final_outputs = serde_json::Map::new();
        for (s, v) in model.outputs.signals.iter().zip(y) {
            final_outputs.insert(s.name.clone(), serde_json::json!(v));
        }
        let mut final_state = serde_json::Map::new();
        for (s, v) in model.states.signals.iter().zip(&outcome.state) {
            final_state.insert(s.name.clone(), serde_json::json!(v));
        }
        let j = serde_json::json!({
            "summary": summary,
            "solver": solver,
            "dt": dt,
            "final_state": final_state,
            "final_outputs": final_outputs,
            "log": a.log.as_ref().map(|p| p.display().to_string()),
        });
        say!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
    } else {
        say!(
            "flexair simulate: {} ({} states), {solver}, dt = {} s",
            model.name,
            model.n_states(),
            crate::output::num(dt)
        );
        say!(
            "  t = {:.3} s: altitude {:.2} m, airspeed {:.3} m/s, alpha {:.3} deg, theta {:.3} deg, phi {:.3} deg, psi {:.3} deg",
            summary.final_time,
            y[out::ALTITUDE],
            y[out::AIRSPEED],
            y[out::ALPHA].to_degrees(),
            y[out::THETA].to_degrees(),
            y[out::PHI].to_degrees(),
            y[out::PSI].to_degrees()
        );
        say!(
            "  load factor nz: min {:.4}, max {:.4} (sampled every {log_every} steps)",
            summary.nz_min,
            summary.nz_max
        );
        say!(
            "  {} steps in {:.3} s wall time: {:.1}x real time",
            summary.steps,
            summary.wall_time_s,
            summary.real_time_factor
        );
        let st = summary.stats;
        say!(
            "  solver stats: steps {}, rejected {}, f-evals {}, Jacobians {}, LU {}, Newton iterations {}",
            st.steps,
            st.rejected_steps,
            st.rhs_evals,
            st.jacobian_evals,
            st.lu_factorizations,
            st.newton_iterations
        );
        if let Some(p) = &a.log {
            say!("  log: {}", p.display());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_solver_has_its_line() {
        let names: Vec<&str> = super::SOLVERS.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, flexair_core::integrate::SOLVER_NAMES);
    }
}
