//! `flexair params`: every numeric field of an aircraft with its path, value and unit
//! ([`flexair_core::params`]), as a table or JSON.

use crate::setflags::SetFlags;
use clap::Args;
use flexair_core::Error;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ParamsArgs {
    /// Aircraft file (.toml, .yaml or .yml).
    pub file: PathBuf,
    /// Print a JSON list of objects with keys `path`, `value`, `unit`.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub set: SetFlags,
}

pub fn run(a: ParamsArgs) -> Result<(), Error> {
    let params = a.set.load(&a.file)?.params();
    if a.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&params).unwrap_or_default()
        );
        return Ok(());
    }
    let values: Vec<String> = params.iter().map(|p| format!("{:?}", p.value)).collect();
    let wp = params
        .iter()
        .map(|p| p.path.len())
        .max()
        .unwrap_or(0)
        .max(4);
    let wv = values.iter().map(String::len).max().unwrap_or(0).max(5);
    say!("{:<wp$}  {:>wv$}  unit", "path", "value");
    for (p, v) in params.iter().zip(&values) {
        say!("{:<wp$}  {:>wv$}  {}", p.path, v, p.unit);
    }
    Ok(())
}
