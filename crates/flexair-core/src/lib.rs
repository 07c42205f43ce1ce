//! flexair-core: the flexible-aircraft model, its equations of motion, integrators and the
//! aircraft file loader.
//!
//! Data flow (ARCHITECTURE.md): file --[`spec::load`]--> [`spec::AircraftSpec`]
//! --[`model::build()`]--> [`model::Model`] (made of [`components`]) -->
//! [`dynamics::Evaluator`] (an [`ode::OdeSystem`]) --> [`integrate`] / [`sim`] --> [`log`]
//! (MCAP). [`params`] addresses every numeric field of a loaded aircraft by a path.

pub mod atmosphere;
pub mod components;
pub mod dynamics;
pub mod error;
pub mod fd;
pub mod flutter;
pub mod freqresp;
pub mod gust_family;
pub mod integrate;
pub mod linearize;
pub mod log;
pub mod model;
pub mod nastran;
pub mod ode;
pub mod params;
pub mod plot;
pub mod run;
pub mod sim;
pub mod small_linalg;
pub mod spec;
pub mod synthetic;
pub mod trim;
pub mod turbulence_loads;
pub mod unsteady_fit;

pub use error::{ConfigErrors, Diagnostic, Error};

use std::path::Path;
use std::sync::Arc;

/// An aircraft file loaded and validated.
#[derive(Debug, Clone)]
pub struct LoadedAircraft {
    /// The validated model.
    pub model: Arc<model::Model>,
    /// The spec with its source text and positions.
    pub source: spec::load::Located<spec::AircraftSpec>,
    /// The named parameters changed since the source text was loaded ([`params::apply`]), in
    /// order: the spec holds them, the source text does not (logs record them).
    pub parameters: Vec<(String, f64)>,
}

impl LoadedAircraft {
    /// Every numeric field with its path and unit, in file order ([`params::list`]).
    pub fn params(&self) -> Vec<params::Parameter> {
        params::list(self)
    }

    /// This aircraft with the fields at `changes` (path, value) set and validated by the rules
    /// of a file ([`params::apply`]; with the built-in component factories, see
    /// [`params::apply_with`] for others).
    pub fn with_params(&self, changes: &[(String, f64)]) -> Result<LoadedAircraft, Error> {
        params::apply(self, changes)
    }
}

/// Load and validate an aircraft file (TOML or YAML by extension).
pub fn load_aircraft(path: &Path) -> Result<LoadedAircraft, Error> {
    load_aircraft_with(path, &components::Registry::builtin())
}

/// [`load_aircraft`] with the component factories of `registry` (for `[components]`).
pub fn load_aircraft_with(
    path: &Path,
    registry: &components::Registry,
) -> Result<LoadedAircraft, Error> {
    load_aircraft_with_opts(path, registry, spec::external::ExternalOptions::default())
}

/// [`load_aircraft`] with the rules `opts` for external matrix files (whether they may leave
/// the aircraft file's folder, their size limits; docs/aircraft-format.md, *External matrix
/// files*).
pub fn load_aircraft_opts(
    path: &Path,
    opts: spec::external::ExternalOptions,
) -> Result<LoadedAircraft, Error> {
    load_aircraft_with_opts(path, &components::Registry::builtin(), opts)
}

/// [`load_aircraft_with`] and [`load_aircraft_opts`] together.
pub fn load_aircraft_with_opts(
    path: &Path,
    registry: &components::Registry,
    opts: spec::external::ExternalOptions,
) -> Result<LoadedAircraft, Error> {
    let source = spec::load::read_aircraft_with(path, opts)?;
    let model = Arc::new(model::build_with(&source, registry)?);
    Ok(LoadedAircraft {
        model,
        source,
        parameters: vec![],
    })
}

/// Load and validate an aircraft given as a value with the file's structure (a Python dict,
/// say): errors name the field path; `name` is used in messages, and the value is kept (as
/// pretty JSON) as the source attached to logs.
pub fn load_aircraft_value(name: &str, value: &serde_json::Value) -> Result<LoadedAircraft, Error> {
    let text = serde_json::to_string_pretty(value).unwrap_or_default();
    let source = spec::load::from_value(name, value, text, spec::load::Format::Yaml)?;
    let model = Arc::new(model::build(&source)?);
    Ok(LoadedAircraft {
        model,
        source,
        parameters: vec![],
    })
}

/// Load and validate aircraft text; `file` is used in messages.
pub fn load_aircraft_str(
    file: &str,
    text: &str,
    format: spec::load::Format,
) -> Result<LoadedAircraft, Error> {
    let source = spec::load::parse_str(file, text, format)?;
    let model = Arc::new(model::build(&source)?);
    Ok(LoadedAircraft {
        model,
        source,
        parameters: vec![],
    })
}
