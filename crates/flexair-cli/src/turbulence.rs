//! `flexair turbulence`: continuous-turbulence loads in the frequency domain from the linear
//! model at a trim (docs/load-cases.md, *Continuous turbulence*).

use crate::gust::Design;
use crate::output::num;
use crate::trimflags::TrimFlags;
use clap::Args;
use flexair_core::Error;
use flexair_core::sim::scenario::Cs25Spec;
use flexair_core::turbulence_loads::{self, FrequencyGrid, Intensity, TurbulenceJob};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct TurbulenceArgs {
    /// Aircraft file.
    pub file: PathBuf,
    #[command(flatten)]
    pub set: crate::setflags::SetFlags,
    #[command(flatten)]
    pub target: TrimFlags,
    /// Frequency grid START:STOP:N (Hz, N points spaced logarithmically).
    #[arg(long, default_value = "0.01:20:1000")]
    pub frequencies: String,
    /// U_sigma by CS 25.341(b) (the default); with --z-mo-m, --mlw-kg, --mtow-kg, --mzfw-kg the
    /// alleviation factor F_g, with --vc-eas-m-s and --vd-eas-m-s the V_C-V_D factor.
    #[arg(long, value_enum, conflicts_with = "u_sigma_m_s")]
    pub design: Option<Design>,
    /// The turbulence intensity U_sigma (m/s TAS) instead of CS 25.341(b).
    #[arg(long)]
    pub u_sigma_m_s: Option<f64>,
    /// CS-25: maximum operating altitude Z_mo (m).
    #[arg(long, conflicts_with = "u_sigma_m_s")]
    pub z_mo_m: Option<f64>,
    /// CS-25: maximum landing weight (kg).
    #[arg(long, conflicts_with = "u_sigma_m_s")]
    pub mlw_kg: Option<f64>,
    /// CS-25: maximum take-off weight (kg).
    #[arg(long, conflicts_with = "u_sigma_m_s")]
    pub mtow_kg: Option<f64>,
    /// CS-25: maximum zero-fuel weight (kg).
    #[arg(long, conflicts_with = "u_sigma_m_s")]
    pub mzfw_kg: Option<f64>,
    /// CS-25: design cruise speed V_C (m/s EAS).
    #[arg(long, requires = "vd_eas_m_s")]
    pub vc_eas_m_s: Option<f64>,
    /// CS-25: design dive speed V_D (m/s EAS).
    #[arg(long, requires = "vc_eas_m_s")]
    pub vd_eas_m_s: Option<f64>,
    /// Lateral turbulence (v) instead of vertical (w).
    #[arg(long)]
    pub lateral: bool,
    /// Scale length of the von Karman spectrum (m).
    #[arg(long, default_value_t = 762.0)]
    pub scale_length_m: f64,
    /// Scenario file: its steady environment (atmosphere, gravity, constant wind) is used.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the response PSDs to PREFIX.psd.svg.
    #[arg(long)]
    pub plot: Option<String>,
}

/// The job of the arguments.
pub fn job(a: &TurbulenceArgs) -> Result<TurbulenceJob, Error> {
    let bad = || {
        Error::invalid(
            format!("--frequencies `{}`", a.frequencies),
            "expected START:STOP:N (Hz, N points spaced logarithmically)",
        )
    };
    let parts: Vec<&str> = a.frequencies.split(':').map(str::trim).collect();
    let grid = match parts.as_slice() {
        [start, stop, n] => FrequencyGrid {
            start_hz: start.parse().map_err(|_| bad())?,
            stop_hz: stop.parse().map_err(|_| bad())?,
            n: n.parse().map_err(|_| bad())?,
        },
        _ => return Err(bad()),
    };
    let data = [a.z_mo_m, a.mlw_kg, a.mtow_kg, a.mzfw_kg];
    let intensity = match a.u_sigma_m_s {
        Some(u) => Intensity::Given(u),
        None if data.iter().all(Option::is_none) => {
            if a.vc_eas_m_s.is_some() {
                return Err(Error::invalid(
                    "--vc-eas-m-s",
                    "the V_C-V_D factor needs the aircraft data too (--z-mo-m, --mlw-kg, --mtow-kg, --mzfw-kg)",
                ));
            }
            Intensity::Cs25(None)
        }
        None => {
            let need = |v: Option<f64>, flag: &str| {
                v.ok_or_else(|| {
                    Error::invalid(
                        format!("--{flag}"),
                        "the alleviation factor F_g needs all of --z-mo-m, --mlw-kg, --mtow-kg, --mzfw-kg",
                    )
                })
            };
            Intensity::Cs25(Some(Cs25Spec {
                z_mo_m: need(a.z_mo_m, "z-mo-m")?,
                mlw_kg: need(a.mlw_kg, "mlw-kg")?,
                mtow_kg: need(a.mtow_kg, "mtow-kg")?,
                mzfw_kg: need(a.mzfw_kg, "mzfw-kg")?,
                vc_eas_m_s: a.vc_eas_m_s,
                vd_eas_m_s: a.vd_eas_m_s,
            }))
        }
    };
    Ok(TurbulenceJob {
        lateral: a.lateral,
        grid,
        scale_length_m: a.scale_length_m,
        intensity,
        ..TurbulenceJob::default()
    })
}

pub fn run(a: TurbulenceArgs) -> Result<(), Error> {
    let loaded = a.set.load(&a.file)?;
    let model = loaded.model.clone();
    let job = job(&a)?;
    let plot = a
        .plot
        .as_deref()
        .map(|p| PathBuf::from(format!("{p}.psd.svg")));
    if let Some(p) = &plot {
        crate::output::check_file(
            "--plot",
            p,
            &["svg"],
            &[(a.file.as_path(), "the aircraft file")],
        )?;
    }
    let env_spec = crate::scenario::environment_spec(a.scenario.as_deref())?;
    let r = turbulence_loads::trim_and_run(&model, &env_spec, &a.target.targets(), &job)?;
    if let Some(p) = &plot {
        let title = a
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        crate::output::write(p, &turbulence_loads::psd_plot(&r, &title))?;
    }
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    if a.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&turbulence_loads::to_json(&r)).unwrap_or_default()
        );
        return Ok(());
    }
    say!(
        "{} turbulence, U_sigma = {} m/s TAS at {} m, {} m/s TAS ({} frequency response)",
        r.direction,
        num(r.u_sigma_m_s),
        num(r.altitude_m),
        num(r.airspeed_m_s),
        r.method
    );
    say!(
        "{:<24} {:>4} {:>14} {:>8} {:>14} {:>14} {:>14}",
        "station",
        "load",
        "A-bar",
        "N0 (Hz)",
        "1 g",
        "limit max",
        "limit min"
    );
    let row = |s: &str, c: &str, q: &turbulence_loads::Quantity| -> Result<(), Error> {
        say!(
            "{:<24} {:>4} {:>14} {:>8} {:>14} {:>14} {:>14}",
            s,
            c,
            num(q.a_bar),
            num(q.n0_hz),
            num(q.value_1g),
            num(q.limit_max),
            num(q.limit_min)
        );
        Ok(())
    };
    for (s, comps) in &r.stations {
        for (c, q) in comps {
            row(s, c, q)?;
        }
    }
    row("(aircraft)", "nz", &r.nz)?;
    Ok(())
}
