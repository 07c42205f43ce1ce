//! `flexair fit-aero`: fit rational function approximations to the tabulated GAFs and write
//! the aircraft file with the fitted models.
//!
//! A TOML aircraft written to a TOML output is edited in place (`toml_edit`): only
//! `gaf.unsteady.models` is replaced (or added after the tables of `gaf.unsteady`),
//! `gaf.quasi_steady` removed and, with `--lags`, `gaf.unsteady.fit.lags` set; every other
//! byte of the file, comments and ordering included, stays. YAML (in or out), a change of
//! format, `--set` (whose changed values must be in the output), or a `[gaf]` or
//! `[gaf.unsteady]` written inline write the whole spec anew, without the file's comments.

use crate::setflags::SetFlags;
use clap::Args;
use flexair_core::Error;
use flexair_core::spec::RfaModelSpec;
use flexair_core::spec::load::Format;
use flexair_core::unsteady_fit::{FitOutcome, NodeFitReport};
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
    /// Default: as the file says, else chosen automatically.
    #[arg(long)]
    pub lags: Option<usize>,
    /// Run p-k on the table (clamped) at this altitude (m) over `--pk-speeds`, and report the
    /// fit error at its flutter reduced frequency; the automatic lag choice then weights the
    /// error around that k (as `gaf.unsteady.fit.focus_k` would).
    #[arg(long, requires = "pk_speeds")]
    pub pk_altitude: Option<f64>,
    /// True airspeeds START:STOP:STEP (m/s) of the p-k run of `--pk-altitude`.
    #[arg(long, requires = "pk_altitude")]
    pub pk_speeds: Option<String>,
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

/// The flutter reduced frequency of p-k on the table (clamped), if p-k finds flutter.
fn pk_flutter_k(
    loc: &flexair_core::spec::load::Located<flexair_core::spec::AircraftSpec>,
    altitude: f64,
    speeds: &[f64],
) -> Result<Option<(f64, f64, f64)>, Error> {
    let aircraft = flexair_core::LoadedAircraft {
        model: std::sync::Arc::new(flexair_core::model::build(loc)?),
        source: loc.clone(),
        parameters: vec![],
    };
    let mut opts = flexair_core::flutter::FlutterOptions::at_altitude(altitude);
    opts.clamped = true;
    let r = flexair_core::flutter::pk::sweep(&aircraft, speeds, &opts)?;
    let b = loc
        .spec
        .gaf
        .as_ref()
        .map_or(1.0, |g| g.reference_semichord_m);
    Ok(r.flutter().map(|f| {
        let k = 2.0 * std::f64::consts::PI * f.frequency_hz * b / f.airspeed;
        (k, f.airspeed, f.frequency_hz)
    }))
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
    let pk_speeds = a
        .pk_speeds
        .as_deref()
        .map(|s| crate::flutter::parse_range("pk-speeds", s))
        .transpose()?;
    let loc = a.set.load_spec(&a.file)?;
    let mut spec = loc.spec.clone();
    let gaf = spec
        .gaf
        .as_mut()
        .ok_or_else(|| Error::invalid("gaf", "the file has no [gaf] section"))?;
    if let (Some(n), Some(u)) = (a.lags, gaf.unsteady.as_mut()) {
        u.fit.lags = Some(n);
    }
    let pk = match (a.pk_altitude, &pk_speeds) {
        (Some(alt), Some(speeds)) => Some(pk_flutter_k(&loc, alt, speeds)?),
        _ => None,
    };
    // The p-k flutter k steers the automatic choice (a focus) and is reported.
    let mut fit_gaf = gaf.clone();
    if let (Some(Some((k, _, _))), Some(u)) = (pk, fit_gaf.unsteady.as_mut()) {
        u.fit.focus_k.get_or_insert_with(Vec::new).push(k);
    }
    let outcome = flexair_core::unsteady_fit::fit_with(&fit_gaf, &[])?;
    if let Some(u) = gaf.unsteady.as_mut() {
        u.models = outcome.models.clone();
    }
    gaf.quasi_steady = None;
    let sets: String = a
        .set
        .set
        .iter()
        .map(|(p, v)| format!(" --set {p}={v}"))
        .collect();
    let command = format!("flexair fit-aero {}{sets}", a.file.display());
    // In place where the file allows it (TOML to TOML, no --set, `[gaf]` and
    // `[gaf.unsteady]` written as tables, not inline); else the whole spec anew.
    let edited = (format == Format::Toml && loc.format == Format::Toml && a.set.set.is_empty())
        .then(|| {
            let note = format!(
                "# gaf.unsteady.models written by `{command}`: fitted to gaf.unsteady.tabulated ({}).",
                summary(&outcome)
            );
            models_in_place(&loc.source, &outcome.models, a.lags, &note).ok()
        })
        .flatten();
    let in_place = edited.is_some();
    let text = if let Some(t) = edited {
        t
    } else {
        let body = flexair_core::unsteady_fit::spec_text(&spec, format)?;
        format!(
            "# Written by `{command}`: gaf.unsteady.models fitted to gaf.unsteady.tabulated.\n{body}"
        )
    };
    // The written file must load as a valid model.
    flexair_core::load_aircraft_str(&out.display().to_string(), &text, format)?;
    crate::output::write(&out, &text)?;
    if a.json {
        let j = serde_json::json!({
            "nodes": outcome.reports,
            "automatic": outcome.auto,
            "pk_flutter": pk.map(|p| p.map(|(k, v, f)| serde_json::json!({
                "k": k, "airspeed_m_s": v, "frequency_hz": f
            }))),
            "in_place": in_place,
            "out": out.display().to_string(),
        });
        say!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
        return Ok(());
    }
    let g = loc.spec.gaf.as_ref().expect("checked above");
    say!(
        "fitted {} node(s); written to {}{}",
        outcome.reports.len(),
        out.display(),
        if in_place {
            " (the file's text kept, gaf.unsteady.models replaced)"
        } else {
            " (the whole spec written anew: the file's comments are not kept)"
        }
    );
    say!("lags: {}", summary(&outcome));
    match pk {
        Some(Some((k, v, f))) => say!(
            "p-k on the table: flutter at {} m/s, {} Hz, k = {}",
            crate::output::num(v),
            crate::output::num(f),
            crate::output::num(k)
        ),
        Some(None) => say!("p-k on the table: no flutter over --pk-speeds"),
        None => {}
    }
    for r in &outcome.reports {
        print_node(r, &g.inputs, &g.outputs)?;
    }
    Ok(())
}

/// "N automatic lags [roots] (of C candidates)" or the given roots.
fn summary(o: &FitOutcome) -> String {
    let Some(r) = o.reports.first() else {
        return String::new();
    };
    let roots: Vec<String> = r
        .lag_roots
        .iter()
        .map(|b| crate::output::num(*b).to_string())
        .collect();
    let how = match (r.lag_choice, &o.auto) {
        ("automatic", Some(a)) => format!(
            "chosen automatically from {} candidate sets, score {:.3e}",
            a.candidates, a.score
        ),
        ("given", _) => "gaf.unsteady.fit.lag_roots".to_string(),
        _ => "spaced over the fitted k (gaf.unsteady.fit.lags)".to_string(),
    };
    format!(
        "{} lags, roots [{}], {how}; fitted k up to {}",
        r.lag_roots.len(),
        roots.join(", "),
        crate::output::num(r.k_fit_max)
    )
}

fn print_node(r: &NodeFitReport, inputs: &[String], outputs: &[String]) -> Result<(), Error> {
    say!(
        "Mach {}: RMS relative error {:.3e}, largest entry error {:.3e}",
        crate::output::num(r.mach),
        r.rms_rel,
        r.max_rel
    );
    for f in &r.focus {
        say!(
            "  error at k = {}: {:.3e} (||Q_fit - Q||_F / ||Q||_F)",
            crate::output::num(f.k),
            f.error
        );
    }
    let w = inputs.iter().map(|s| s.len().max(9)).collect::<Vec<_>>();
    let mut head = format!("  {:<24}", "max rel. error");
    for (i, n) in inputs.iter().enumerate() {
        head.push_str(&format!(" {:>w$}", n, w = w[i]));
    }
    say!("{head}");
    for (ri, row) in r.entry_max_rel.iter().enumerate() {
        let mut line = format!("  {:<24}", outputs[ri]);
        for (i, v) in row.iter().enumerate() {
            line.push_str(&format!(" {:>w$.2e}", v, w = w[i]));
        }
        say!("{line}");
    }
    Ok(())
}

/// The aircraft TOML `text` with `gaf.unsteady.models` replaced by `models` (placed where the
/// old models were, else after the other tables of `gaf.unsteady`), `gaf.quasi_steady`
/// removed and, with `lags`, `gaf.unsteady.fit.lags` set; `note` (comment lines) precedes the
/// models. Everything else is kept as written.
pub fn models_in_place(
    text: &str,
    models: &[RfaModelSpec],
    lags: Option<usize>,
    note: &str,
) -> Result<String, Error> {
    use toml_edit::{DocumentMut, Item, value};
    let bad = |m: String| Error::invalid("output", m);
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| bad(format!("the aircraft file as TOML: {e}")))?;
    // The models as TOML tables, from the spec's own serialization.
    #[derive(serde::Serialize)]
    struct U<'a> {
        models: &'a [RfaModelSpec],
    }
    #[derive(serde::Serialize)]
    struct G<'a> {
        unsteady: U<'a>,
    }
    #[derive(serde::Serialize)]
    struct W<'a> {
        gaf: G<'a>,
    }
    let m_text = toml::to_string(&W {
        gaf: G {
            unsteady: U { models },
        },
    })
    .map_err(|e| bad(e.to_string()))?;
    let m_doc: DocumentMut = m_text
        .parse()
        .map_err(|e: toml_edit::TomlError| bad(e.to_string()))?;
    let mut aot = m_doc["gaf"]["unsteady"]["models"]
        .as_array_of_tables()
        .cloned()
        .ok_or_else(|| bad("no fitted models".into()))?;
    for t in aot.iter_mut() {
        t.set_position(None);
        t.decor_mut().clear();
    }
    if let Some(first) = aot.get_mut(0) {
        first.decor_mut().set_prefix(format!("\n{note}\n"));
    }
    let gaf = doc
        .get_mut("gaf")
        .and_then(Item::as_table_mut)
        .ok_or_else(|| bad("[gaf] is not a table".into()))?;
    gaf.remove("quasi_steady");
    let unsteady = gaf
        .get_mut("unsteady")
        .and_then(Item::as_table_mut)
        .ok_or_else(|| bad("[gaf.unsteady] is not a table".into()))?;
    if let Some(n) = lags {
        let fit = unsteady.entry("fit").or_insert(toml_edit::table());
        match fit {
            Item::Table(t) => {
                t.insert("lags", value(n as i64));
            }
            Item::Value(toml_edit::Value::InlineTable(t)) => {
                t.insert("lags", (n as i64).into());
            }
            _ => return Err(bad("gaf.unsteady.fit is not a table".into())),
        }
    }
    unsteady.insert("models", Item::ArrayOfTables(aot));
    Ok(doc.to_string())
}
