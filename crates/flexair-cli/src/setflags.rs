//! `--set PATH=VALUE`: named parameters ([`flexair_core::params`]) changed on the command line,
//! shared by the subcommands that load an aircraft.

use clap::Args;
use flexair_core::spec::AircraftSpec;
use flexair_core::spec::external::ExternalOptions;
use flexair_core::spec::load::{Located, read_aircraft_with};
use flexair_core::{Error, LoadedAircraft};
use std::path::Path;

#[derive(Debug, Clone, Default, Args)]
pub struct SetFlags {
    /// Set a numeric field of the aircraft, e.g. `--set mass.mass_kg=250000` (repeatable; the
    /// last value of a path counts). `flexair params FILE` lists the paths with their units.
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
    /// Accept external matrix files outside the aircraft file's folder (`..`, absolute paths,
    /// symbolic links out), refused by default (docs/aircraft-format.md, *External matrix
    /// files*).
    #[arg(long)]
    pub allow_external_files: bool,
}

/// `PATH=VALUE` -> (path, value); the message names the argument.
fn parse_set(s: &str) -> Result<(String, f64), String> {
    let (path, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected PATH=VALUE, e.g. mass.mass_kg=250000"))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(format!("`{s}`: the path before `=` is empty"));
    }
    let v = value
        .trim()
        .parse::<f64>()
        .map_err(|_| format!("`{s}`: `{}` is not a number", value.trim()))?;
    Ok((path.to_string(), v))
}

impl SetFlags {
    /// Load `file` and apply the changes (validated like the file itself).
    pub fn load(&self, file: &Path) -> Result<LoadedAircraft, Error> {
        let loaded = flexair_core::load_aircraft_opts(file, self.external())?;
        loaded.with_params(&self.set)
    }

    /// Read the spec of `file` with the changes set (paths, finiteness and integers checked;
    /// for commands that work on the spec before it is a model, e.g. `fit-aero`).
    pub fn load_spec(&self, file: &Path) -> Result<Located<AircraftSpec>, Error> {
        let spec = read_aircraft_with(file, self.external())?;
        if self.set.is_empty() {
            return Ok(spec);
        }
        flexair_core::params::set(&spec, &self.set)
    }

    /// The rules for external matrix files.
    pub fn external(&self) -> ExternalOptions {
        ExternalOptions::allowing_outside(self.allow_external_files)
    }

    /// The changes as `PATH=VALUE`, comma separated (empty when none).
    pub fn describe(&self) -> String {
        self.set
            .iter()
            .map(|(p, v)| format!("{p}={v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::parse_set;

    #[test]
    fn parses_path_value() {
        assert_eq!(
            parse_set("mass.mass_kg=2.5e5").unwrap(),
            ("mass.mass_kg".to_string(), 2.5e5)
        );
        assert_eq!(parse_set("a.b = -1").unwrap(), ("a.b".to_string(), -1.0));
        assert!(
            parse_set("mass.mass_kg")
                .unwrap_err()
                .contains("mass.mass_kg")
        );
        assert!(
            parse_set("mass.mass_kg=heavy")
                .unwrap_err()
                .contains("heavy")
        );
        assert!(parse_set("=1").is_err());
        // Non-finite numbers parse; the core refuses them with the field's position.
        assert!(parse_set("x=inf").unwrap().1.is_infinite());
    }
}
