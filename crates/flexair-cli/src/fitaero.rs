//! `flexair fit-aero`: fit rational function approximations to the tabulated GAFs and write
//! the aircraft file with the fitted models.

use crate::setflags::SetFlags;
use clap::Args;
use flexair_core::Error;
use flexair_core::spec::load::Format;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct FitAeroArgs {
    /// Aircraft file with `gaf.unsteady.tabulated` data.
    pub file: PathBuf,
    /// Output file (.toml, .yaml or .yml; other extensions are refused). Default: FILE with
    /// `.fitted` before the extension. Written only when it loads as a valid model.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Number of lags (overrides `gaf.unsteady.fit.lags`; ignored when lag roots are given).
    #[arg(long)]
    pub lags: Option<usize>,
    /// Print the error report as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub set: SetFlags,
}

/// The output file: `--out`, or FILE with `.fitted` before the extension.
fn out_path(a: &FitAeroArgs) -> PathBuf {
    a.out.clone().unwrap_or_else(|| {
        let stem = a
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let ext = a
            .file
            .extension()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or("toml".into());
        a.file.with_file_name(format!("{stem}.fitted.{ext}"))
    })
}

pub fn run(a: FitAeroArgs) -> Result<(), Error> {
    // The output is checked before anything is fitted, and written only when it is known to
    // load as a valid model (under a temporary name, renamed when complete).
    let out = out_path(&a);
    crate::output::check_file(
        "--out",
        &out,
        &["toml", "yaml", "yml"],
        &[(&a.file, "the aircraft file")],
    )?;
    let format = Format::from_path(&out).unwrap_or(Format::Toml);
    let loc = a.set.load_spec(&a.file)?;
    let (spec, reports) = flexair_core::unsteady_fit::fit_aircraft(&loc.spec, a.lags)?;
    let text = flexair_core::unsteady_fit::spec_text(&spec, format)?;
    let sets: String = a
        .set
        .set
        .iter()
        .map(|(p, v)| format!(" --set {p}={v}"))
        .collect();
    let header = format!(
        "# Written by `flexair fit-aero {}{sets}`: gaf.unsteady.models fitted to gaf.unsteady.tabulated.\n",
        a.file.display()
    );
    let text = format!("{header}{text}");
    // The written file must load as a valid model.
    flexair_core::load_aircraft_str(&out.display().to_string(), &text, format)?;
    crate::output::write(&out, &text)?;
    if a.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&reports).unwrap_or_default()
        );
        return Ok(());
    }
    let g = loc.spec.gaf.as_ref().expect("checked above");
    say!(
        "fitted {} node(s); written to {}",
        reports.len(),
        out.display()
    );
    for r in &reports {
        say!(
            "Mach {}: RMS relative error {:.3e}, largest entry error {:.3e}",
            crate::output::num(r.mach),
            r.rms_rel,
            r.max_rel
        );
        let w = g.inputs.iter().map(|s| s.len().max(9)).collect::<Vec<_>>();
        let mut head = format!("  {:<24}", "max rel. error");
        for (i, n) in g.inputs.iter().enumerate() {
            head.push_str(&format!(" {:>w$}", n, w = w[i]));
        }
        say!("{head}");
        for (ri, row) in r.entry_max_rel.iter().enumerate() {
            let mut line = format!("  {:<24}", g.outputs[ri]);
            for (i, v) in row.iter().enumerate() {
                line.push_str(&format!(" {:>w$.2e}", v, w = w[i]));
            }
            say!("{line}");
        }
    }
    Ok(())
}
