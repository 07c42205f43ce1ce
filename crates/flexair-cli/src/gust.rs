//! `flexair gust`: a family of 1 - cosine gusts from a trim, with the station-load and
//! load-factor envelopes (docs/load-cases.md, *Discrete gusts*).

use crate::output::num;
use crate::trimflags::TrimFlags;
use clap::Args;
use flexair_core::Error;
use flexair_core::gust_family::{
    self, FamilyDirection, GustAmplitude, GustFamily, GustFamilyResult,
};
use flexair_core::sim::scenario::Cs25Spec;
use std::path::{Path, PathBuf};

/// The amplitude rule of `--design`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Design {
    /// CS 25.341(a): U_ds = U_ref F_g (H/107)^(1/6).
    Cs25,
}

#[derive(Debug, Args)]
pub struct GustArgs {
    /// Aircraft file.
    pub file: PathBuf,
    #[command(flatten)]
    pub set: crate::setflags::SetFlags,
    #[command(flatten)]
    pub target: TrimFlags,
    /// Gust gradients H: START:STOP:N (N evenly spaced values, metres) or one value.
    #[arg(long, default_value = "9:107:10")]
    pub gradients: String,
    /// Amplitude by design rule (with --z-mo-m, --mlw-kg, --mtow-kg, --mzfw-kg).
    #[arg(long, value_enum, conflicts_with = "amplitude_m_s")]
    pub design: Option<Design>,
    /// Peak gust velocity (m/s TAS) of every gradient, instead of --design.
    #[arg(long, allow_negative_numbers = true)]
    pub amplitude_m_s: Option<f64>,
    /// CS-25: maximum operating altitude Z_mo (m).
    #[arg(long, requires = "design")]
    pub z_mo_m: Option<f64>,
    /// CS-25: maximum landing weight (kg).
    #[arg(long, requires = "design")]
    pub mlw_kg: Option<f64>,
    /// CS-25: maximum take-off weight (kg).
    #[arg(long, requires = "design")]
    pub mtow_kg: Option<f64>,
    /// CS-25: maximum zero-fuel weight (kg).
    #[arg(long, requires = "design")]
    pub mzfw_kg: Option<f64>,
    /// CS-25: design cruise speed V_C (m/s EAS); with --vd-eas-m-s the gust velocity falls
    /// linearly to half at V_D.
    #[arg(long, requires = "vd_eas_m_s")]
    pub vc_eas_m_s: Option<f64>,
    /// CS-25: design dive speed V_D (m/s EAS).
    #[arg(long, requires = "vc_eas_m_s")]
    pub vd_eas_m_s: Option<f64>,
    /// Lateral gusts (right and left) instead of vertical (up and down).
    #[arg(long)]
    pub lateral: bool,
    /// Simulated time per gust (s).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Integration step (s).
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    pub dt: f64,
    /// Solver (`flexair simulate --solver help` lists them).
    #[arg(long, default_value = "rk4")]
    pub solver: String,
    /// Time the gust starts (s).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub start: f64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Scenario file: its environment (atmosphere, gravity, constant wind) is used; its own
    /// gusts and turbulence are not.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Print JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write time histories and correlated-load plots: PREFIX.nz.svg and, per station,
    /// PREFIX.STATION.svg (time histories) and PREFIX.STATION.potato.svg.
    #[arg(long)]
    pub plot: Option<String>,
}

/// Parse `START:STOP:N` (N evenly spaced values) or a single value.
pub fn parse_count_range(flag: &str, s: &str) -> Result<Vec<f64>, Error> {
    let bad = |m: String| Error::invalid(format!("--{flag} `{s}`"), m);
    let parts: Vec<&str> = s.split(':').map(str::trim).collect();
    let number = |t: &str| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("`{t}` is not a finite number")))
    };
    match parts.as_slice() {
        [v] => Ok(vec![number(v)?]),
        [a, b, n] => {
            let (a, b) = (number(a)?, number(b)?);
            let n: usize = n
                .parse()
                .ok()
                .filter(|n| (1..=10_000).contains(n))
                .ok_or_else(|| {
                    bad(format!(
                        "N must be a whole number from 1 to 10000, found `{n}`"
                    ))
                })?;
            if !(b >= a) {
                return Err(bad(format!("STOP must be >= START, found {b} < {a}")));
            }
            Ok(GustFamily::gradients(a, b, n))
        }
        _ => Err(bad("expected START:STOP:N or a single value".into())),
    }
}

/// The family of the arguments.
pub fn family(a: &GustArgs) -> Result<GustFamily, Error> {
    let gradients = parse_count_range("gradients", &a.gradients)?;
    let amplitude = match (a.design, a.amplitude_m_s) {
        (Some(Design::Cs25), None) => {
            let need = |v: Option<f64>, flag: &str| {
                v.ok_or_else(|| {
                    Error::invalid(
                        "--design cs25",
                        format!("needs --{flag} (and --z-mo-m, --mlw-kg, --mtow-kg, --mzfw-kg) for the alleviation factor F_g"),
                    )
                })
            };
            GustAmplitude::Cs25(Cs25Spec {
                z_mo_m: need(a.z_mo_m, "z-mo-m")?,
                mlw_kg: need(a.mlw_kg, "mlw-kg")?,
                mtow_kg: need(a.mtow_kg, "mtow-kg")?,
                mzfw_kg: need(a.mzfw_kg, "mzfw-kg")?,
                vc_eas_m_s: a.vc_eas_m_s,
                vd_eas_m_s: a.vd_eas_m_s,
            })
        }
        (None, Some(u)) => GustAmplitude::Given(u),
        _ => {
            return Err(Error::invalid(
                "gust amplitude",
                "give --design cs25 (with --z-mo-m, --mlw-kg, --mtow-kg, --mzfw-kg) or --amplitude-m-s",
            ));
        }
    };
    let mut f = GustFamily::new(gradients, amplitude);
    f.direction = if a.lateral {
        FamilyDirection::Lateral
    } else {
        FamilyDirection::Vertical
    };
    f.duration_s = a.duration;
    f.dt_s = a.dt;
    f.solver = a.solver.clone();
    f.start_s = a.start;
    f.threads = a.threads;
    f.history_every = if a.plot.is_some() {
        (0.01 / a.dt).round().max(1.0) as usize
    } else {
        0
    };
    Ok(f)
}

fn plot_paths(prefix: &str, result_stations: &[String]) -> Vec<(String, PathBuf)> {
    let mut v = vec![("nz".to_string(), PathBuf::from(format!("{prefix}.nz.svg")))];
    for s in result_stations {
        v.push((s.clone(), PathBuf::from(format!("{prefix}.{s}.svg"))));
        v.push((
            format!("{s}.potato"),
            PathBuf::from(format!("{prefix}.{s}.potato.svg")),
        ));
    }
    v
}

pub fn run(a: GustArgs) -> Result<(), Error> {
    let loaded = a.set.load(&a.file)?;
    let model = loaded.model.clone();
    let fam = family(&a)?;
    let channels = gust_family::station_channels(&model);
    let stations: Vec<String> = {
        let mut s: Vec<String> = channels.iter().map(|c| c.station.clone()).collect();
        s.dedup();
        s
    };
    let plots = a
        .plot
        .as_deref()
        .map(|p| plot_paths(p, &stations))
        .unwrap_or_default();
    for (_, p) in &plots {
        crate::output::check_file(
            "--plot",
            p,
            &["svg"],
            &[(a.file.as_path(), "the aircraft file")],
        )?;
    }
    let env_spec = crate::scenario::environment_spec(a.scenario.as_deref())?;
    let result = gust_family::trim_and_run(&model, &env_spec, &a.target.targets(), &fam)?;
    for (what, p) in &plots {
        write_plot(&result, what, p, &a.file)?;
    }
    if a.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&gust_family::to_json(&result)).unwrap_or_default()
        );
    } else {
        print_table(&result)?;
    }
    Ok(())
}

fn write_plot(r: &GustFamilyResult, what: &str, path: &Path, file: &Path) -> Result<(), Error> {
    let title = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let svg = match what.strip_suffix(".potato") {
        Some(station) => gust_family::plots::potato(r, station, &title),
        None if what == "nz" => gust_family::plots::nz(r, &title),
        None => gust_family::plots::histories(r, what, &title),
    };
    crate::output::write(path, &svg)
}

fn print_table(r: &GustFamilyResult) -> Result<(), Error> {
    say!(
        "{} gusts; load factor nz {} .. {} (max at H = {} m {}, min at H = {} m {})",
        r.cases.len(),
        num(r.nz.min),
        num(r.nz.max),
        num(r.nz.gradient_m_max),
        r.nz.sense_max,
        num(r.nz.gradient_m_min),
        r.nz.sense_min
    );
    if r.stations.is_empty() {
        say!("no monitoring stations in the aircraft file: only the load factor is reported");
        return Ok(());
    }
    say!(
        "{:<24} {:>4} {:>14} {:>10} {:>8} {:>14} {:>10} {:>8}",
        "station",
        "load",
        "max",
        "H (m)",
        "t (s)",
        "min",
        "H (m)",
        "t (s)"
    );
    for (s, comps) in &r.stations {
        for (c, e) in comps {
            say!(
                "{:<24} {:>4} {:>14} {:>10} {:>8} {:>14} {:>10} {:>8}",
                s,
                c,
                num(e.max),
                format!("{} {}", num(e.gradient_m_max), e.sense_max),
                num(e.t_max),
                num(e.min),
                format!("{} {}", num(e.gradient_m_min), e.sense_min),
                num(e.t_min)
            );
        }
    }
    Ok(())
}
