//! `flexair`: the command-line front end. Thin: argument parsing, progress, formatting; all
//! work is done by flexair-core. A library so that the `flexair` binary (`src/main.rs`) and the
//! Python package's console script (`flexair._cli`, through the extension module) run the same
//! code: [`run`] takes the arguments and returns the exit status.

use clap::{Parser, Subcommand};
use flexair_core::Error;
use std::path::PathBuf;

/// `println!` whose write error is the function's error (`?`): a full disk or a closed pipe
/// ends the command with a non-zero exit code instead of losing the output
/// (`output::stdout_error`, `finish`).
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($t)*).map_err(crate::output::stdout_error)?
    }};
}

mod check;
mod fitaero;
mod flutter;
mod gust;
mod import;
mod linearize;
mod logcmd;
mod output;
mod params;
mod scenario;
mod setflags;
mod signals;
mod simulate;
mod study;
mod trim;
mod trimflags;
mod turbulence;

/// Integrated flight mechanics and aeroelastic simulation of flexible aircraft.
#[derive(Debug, Parser)]
#[command(name = "flexair", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate an aircraft file and print a summary of the model.
    Check {
        /// Aircraft file (.toml, .yaml or .yml).
        file: PathBuf,
        #[command(flatten)]
        set: setflags::SetFlags,
    },
    /// List every numeric field of an aircraft: path (for `--set PATH=VALUE`), value, unit.
    Params(params::ParamsArgs),
    /// Print the JSON Schema of the aircraft (or scenario) file format.
    Schema {
        /// Print the scenario-file schema instead.
        #[arg(long)]
        scenario: bool,
    },
    /// Simulate from the file's initial condition (or a trim) and write an MCAP log.
    Simulate(simulate::SimulateArgs),
    /// Trim the aircraft for a flight condition.
    Trim(trim::TrimArgs),
    /// Trim, linearize and print the modal table (and write the named matrices).
    Linearize(linearize::LinearizeArgs),
    /// Fit rational function approximations (Roger, minimum-state) to tabulated GAFs.
    FitAero(fitaero::FitAeroArgs),
    /// Flutter and aeroservoelastic stability: eigenvalue sweeps over airspeed or gain.
    Flutter(flutter::FlutterArgs),
    /// Discrete gusts: a family of 1 - cosine gusts from a trim, with the station-load and
    /// load-factor envelopes.
    Gust(gust::GustArgs),
    /// Continuous turbulence: A-bar, N0 and the CS 25.341(b) limit loads of every station from
    /// the linear model at a trim.
    Turbulence(turbulence::TurbulenceArgs),
    /// Studies: one task (trim, linearize, flutter, gust, simulate) over the cases of a study file, on every
    /// core, one row per case in a Parquet or JSON Lines table (docs/studies.md).
    Study(study::StudyArgs),
    /// Import models from other tools: `nastran` (SOL 103 F06 modes, SOL 145 QHH OP4).
    Import(import::ImportArgs),
    /// MCAP log tools: `recover` a truncated or damaged log.
    Log(logcmd::LogArgs),
}

/// Run the command line `args` (the program name first, as `std::env::args_os`) and return the
/// exit status: 0 on success, 1 for a failed command, 2 for bad input, 130 after Ctrl-C, 141
/// when standard output was closed, clap's status for an argument error (its message printed).
pub fn run<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    let cli = match Cli::try_parse_from(&args) {
        Ok(cli) => cli,
        // `simulate --solver help` lists the solvers even without an aircraft file.
        Err(_) if simulate::solver_help_requested(&args) => {
            return finish(simulate::print_solvers());
        }
        Err(e) => {
            let code = e.exit_code();
            let _ = e.print();
            return u8::try_from(code).unwrap_or(2);
        }
    };
    let result = match cli.command {
        Command::Check { file, set } => check::run(&file, &set),
        Command::Params(args) => params::run(args),
        Command::Schema { scenario } => (|| {
            let schema = if scenario {
                serde_json::to_value(schemars_scenario()).unwrap_or_default()
            } else {
                flexair_core::spec::json_schema()
            };
            say!(
                "{}",
                serde_json::to_string_pretty(&schema).unwrap_or_default()
            );
            Ok(())
        })(),
        Command::Simulate(args) => simulate::run(args),
        Command::Trim(args) => trim::run(args),
        Command::Linearize(args) => linearize::run(args),
        Command::FitAero(args) => fitaero::run(args),
        Command::Flutter(args) => flutter::run(args),
        Command::Gust(args) => gust::run(args),
        Command::Turbulence(args) => turbulence::run(args),
        Command::Study(args) => study::run(args),
        Command::Import(args) => import::run(args),
        Command::Log(args) => logcmd::run(args),
    };
    finish(result)
}

/// The exit code of a command's result; the error (if any) on stderr. Standard output is
/// flushed first: a failure to write it is the command's error.
fn finish(result: Result<(), Error>) -> u8 {
    use std::io::Write as _;
    let result = result.and_then(|()| {
        std::io::stdout()
            .flush()
            .map_err(crate::output::stdout_error)
    });
    match result {
        Ok(()) => 0,
        // The reader of the pipe stopped reading (`| head`): no message, the exit code of a
        // process ended by SIGPIPE (128 + 13) as a shell reports it.
        Err(e) if output::is_broken_pipe(&e) => 141,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            match e {
                Error::Config(_) => 2,
                // 128 + SIGINT, as a shell reports a process ended by Ctrl-C.
                Error::Interrupted { .. } => 130,
                _ => 1,
            }
        }
    }
}

fn schemars_scenario() -> serde_json::Value {
    flexair_core::sim::scenario::json_schema()
}
