//! The error type of flexair-core: one enum, structured variants.

use std::fmt;

/// One problem found in an aircraft or scenario file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Diagnostic {
    /// File name as given by the caller (or `<string>`).
    pub file: String,
    /// 1-based line (0 when unknown).
    pub line: usize,
    /// 1-based column (0 when unknown).
    pub column: usize,
    /// Field path, e.g. `modes[2].shapes.engine_left.rotation` (empty for syntax errors).
    pub path: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Without a position (a dict, an unlocatable value) the field path says where.
        if self.line == 0 {
            write!(f, "{}: ", self.file)?;
        } else {
            write!(f, "{}:{}:{}: ", self.file, self.line, self.column)?;
        }
        if !self.path.is_empty() {
            write!(f, "{}: ", self.path)?;
        }
        f.write_str(&self.message)
    }
}

/// All problems of one file, reported together.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ConfigErrors {
    /// The file the problems are in.
    pub file: String,
    /// Every problem found, in file order where known.
    pub diagnostics: Vec<Diagnostic>,
}

impl fmt::Display for ConfigErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.diagnostics.len();
        write!(
            f,
            "{}: {} problem{} found",
            self.file,
            n,
            if n == 1 { "" } else { "s" }
        )?;
        for d in &self.diagnostics {
            write!(f, "\n  {d}")?;
        }
        Ok(())
    }
}

/// Errors of flexair-core.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The aircraft or scenario file is invalid (every problem listed).
    #[error("{0}")]
    Config(ConfigErrors),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A settings struct failed validation.
    #[error("invalid setting `{field}`: {message}")]
    InvalidSetting {
        /// The field.
        field: String,
        /// What was expected.
        message: String,
    },
    /// An unknown integrator name.
    #[error("unknown solver `{name}` (known: {known})")]
    UnknownSolver {
        /// Given name.
        name: String,
        /// Known names.
        known: String,
    },
    /// The state became NaN or infinite.
    #[error("state became non-finite at t = {time:.6} s with solver {solver}: {hint}")]
    NonFiniteState {
        /// Simulation time.
        time: f64,
        /// Integrator.
        solver: String,
        /// Likely cause.
        hint: String,
    },
    /// Newton iterations of an implicit method did not converge.
    #[error(
        "Newton iteration of {solver} did not converge at t = {time:.6} s (scaled residual {residual:.3e}): {hint}"
    )]
    NewtonFailed {
        /// Simulation time.
        time: f64,
        /// Final scaled residual.
        residual: f64,
        /// Integrator.
        solver: String,
        /// Likely cause.
        hint: String,
    },
    /// An adaptive step size fell below the minimum.
    #[error("step size {step:.3e} s below minimum at t = {time:.6} s with solver {solver}")]
    StepSizeTooSmall {
        /// Simulation time.
        time: f64,
        /// Step size.
        step: f64,
        /// Integrator.
        solver: String,
    },
    /// An adaptive integrator needed more internal steps than allowed for one output interval.
    #[error(
        "{solver} needed more than {max_steps} internal steps for one interval at t = {time:.6} s (raise max_steps, loosen the tolerances, or use an implicit solver if the system is stiff)"
    )]
    TooManySteps {
        /// Simulation time reached.
        time: f64,
        /// The limit (`SolverSettings::max_steps`).
        max_steps: u64,
        /// Integrator.
        solver: String,
    },
    /// A name (input, output, state, mode, ...) that does not exist.
    #[error("unknown {kind} `{name}` (known: {known})")]
    UnknownName {
        /// What kind of name.
        kind: String,
        /// Given name.
        name: String,
        /// Known names.
        known: String,
    },
    /// A parameter path ([`crate::params`]) the aircraft does not have.
    #[error("unknown parameter `{path}`{}", nearest_hint(.nearest))]
    UnknownParameter {
        /// The given path.
        path: String,
        /// The nearest existing paths (at most 3, nearest first).
        nearest: Vec<String>,
    },
    /// Invalid argument to an API call (shapes, NaN, ranges).
    #[error("invalid {what}: {message}")]
    InvalidArgument {
        /// The argument.
        what: String,
        /// What was expected.
        message: String,
    },
    /// Trim failed; the diagnosis says why.
    #[error("{0}")]
    Trim(Box<crate::trim::TrimFailure>),
    /// The run was stopped from outside (a signal, a keyboard interrupt).
    #[error("interrupted at t = {time:.6} s")]
    Interrupted {
        /// Simulation time reached.
        time: f64,
    },
    /// Writing the MCAP log failed.
    #[error("log {path}: {message}")]
    Log {
        /// The log file.
        path: String,
        /// The cause.
        message: String,
    },
}

/// `; nearest: a, b, c` for [`Error::UnknownParameter`].
fn nearest_hint(nearest: &[String]) -> String {
    if nearest.is_empty() {
        "; the aircraft has no numeric fields".into()
    } else {
        format!(
            "; nearest: {}",
            nearest
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

impl Error {
    /// An [`Error::InvalidArgument`].
    pub fn invalid(what: impl Into<String>, message: impl Into<String>) -> Self {
        Self::InvalidArgument {
            what: what.into(),
            message: message.into(),
        }
    }
}
