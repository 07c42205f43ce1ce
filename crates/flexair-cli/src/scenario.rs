//! `--scenario` on the commands that run the model: the scenario file's environment.

use flexair_core::Error;
use flexair_core::dynamics::Environment;
use flexair_core::sim::scenario::EnvironmentSpec;
use std::path::Path;

/// The steady environment (atmosphere, gravity, constant wind) of the scenario file at `path`,
/// or the default one; problems of the file are reported with file, line and field path. Trim,
/// linearization and flutter hold the scenario's gusts and turbulence at zero.
pub fn steady_environment(path: Option<&Path>) -> Result<Environment, Error> {
    match path {
        Some(_) => flexair_core::run::steady_environment(&environment_spec(path)?),
        None => Ok(Environment::default()),
    }
}

/// The `[environment]` section of the scenario file at `path` (checked, problems located), or
/// the default one (`gust` and `turbulence` build their own gusts on its steady part).
pub fn environment_spec(path: Option<&Path>) -> Result<EnvironmentSpec, Error> {
    match path {
        Some(p) => Ok(flexair_core::sim::scenario::read(p)?.spec.environment),
        None => Ok(EnvironmentSpec::default()),
    }
}
