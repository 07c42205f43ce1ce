//! Fitting rational function approximations to the tabulated GAFs of an aircraft file
//! (`flexair fit-aero`). The numerics are in flexair-aero ([`flexair_aero::rfa`],
//! [`flexair_aero::minstate`]); this module converts between the file's spec and those types.
//!
//! Roger: all Mach nodes share the lag roots (given, or spaced automatically over the largest
//! tabulated reduced frequency of all nodes), so the fitted models can be interpolated.
//! Minimum-state: E is fitted together with D and differs per node, so `fit-aero` fits
//! minimum-state models for a single Mach node only (several nodes with a shared R and E can be
//! given directly in the file).
//!
//! [`fit_aircraft`] and [`spec_text`] are `fit-aero` as a whole (the CLI command and Python's
//! `Aircraft.fit_aero` call them).

use crate::error::Error;
use crate::spec::load::Format;
use crate::spec::{AircraftSpec, GafSpec, RfaKind, RfaModelSpec, TabulatedGafSpec};
use faer::Mat;
use flexair_aero::minstate::{MinStateFitOptions, fit_minimum_state};
use flexair_aero::rfa::{LagRoots, RogerFitOptions, TabulatedGaf, auto_lag_roots, fit_roger};

/// Fit error of one node.
#[derive(Debug, Clone, serde::Serialize)]
pub struct NodeFitReport {
    /// Mach number.
    pub mach: f64,
    /// max |Q_fit - Q|_ij / max |Q|_ij per entry (rows x cols).
    pub entry_max_rel: Vec<Vec<f64>>,
    /// Largest entry error.
    pub max_rel: f64,
    /// Overall RMS relative error.
    pub rms_rel: f64,
}

/// GAF columns of rigid-motion inputs (the gust columns `gust_w.Z`, `gust_v.Z` are treated
/// alike: no A1/A2, their rates are not inputs).
const RIGID_COLUMNS: [&str; 5] = ["alpha", "beta", "p_nd", "q_nd", "r_nd"];

/// Fit error of `eval` against `data` ([`flexair_aero::rfa::fit_report`]).
fn report(
    data: &TabulatedGaf,
    eval: impl Fn(f64) -> flexair_aero::complex::CMat,
) -> flexair_aero::rfa::FitReport {
    flexair_aero::rfa::fit_report(data, eval)
}

fn to_mat(m: &[Vec<f64>]) -> Mat<f64> {
    let r = m.len();
    let c = m.first().map(Vec::len).unwrap_or(0);
    Mat::from_fn(r, c, |i, j| m[i].get(j).copied().unwrap_or(f64::NAN))
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn aero_err(path: String) -> impl Fn(flexair_aero::AeroError) -> Error {
    move |e| Error::invalid(path.clone(), e.to_string())
}

/// The tabulated data of one node as flexair-aero's type (validated).
pub fn tabulated(t: &TabulatedGafSpec, path: &str) -> Result<TabulatedGaf, Error> {
    let re: Vec<Mat<f64>> = t.real.iter().map(|m| to_mat(m)).collect();
    let im: Vec<Mat<f64>> = t.imag.iter().map(|m| to_mat(m)).collect();
    TabulatedGaf::from_parts(t.k.clone(), &re, &im).map_err(aero_err(path.to_string()))
}

/// The Roger entry (r, c) fitted with A1 = A2 = 0 (a gust column): least squares over the
/// tabulated k (weighted as the fit) of A0 + sum_l A_l ik / (ik + beta_l) = Q_rc(ik), with
/// A0 = Re Q(0) when the fit is exact at zero.
fn refit_without_rates(
    d: &TabulatedGaf,
    opts: &RogerFitOptions,
    roots: &[f64],
    r: usize,
    c: usize,
    a: &mut [Mat<f64>],
) {
    let nl = roots.len();
    let fixed_a0 = opts.exact_at_zero && d.k.first() == Some(&0.0);
    let a0 = if fixed_a0 { d.q[0][(r, c)].re } else { 0.0 };
    let nu = nl + usize::from(!fixed_a0);
    let mut ata = vec![0.0; nu * nu];
    let mut atb = vec![0.0; nu];
    for (m, &k) in d.k.iter().enumerate() {
        let w = opts.weights.as_ref().map_or(1.0, |w| w[m]);
        let q = d.q[m][(r, c)];
        // Two real equations: the real and imaginary parts.
        let mut re_row = vec![0.0; nu];
        let mut im_row = vec![0.0; nu];
        let off = usize::from(!fixed_a0);
        if !fixed_a0 {
            re_row[0] = 1.0;
        }
        for (l, beta) in roots.iter().enumerate() {
            let den = beta * beta + k * k;
            re_row[off + l] = k * k / den;
            im_row[off + l] = k * beta / den;
        }
        for (row, rhs) in [(&re_row, q.re - a0), (&im_row, q.im)] {
            for i in 0..nu {
                atb[i] += w * row[i] * rhs;
                for j in 0..nu {
                    ata[i * nu + j] += w * row[i] * row[j];
                }
            }
        }
    }
    if !crate::small_linalg::solve_in_place(&mut ata, nu, &mut atb) {
        return;
    }
    let off = usize::from(!fixed_a0);
    a[0][(r, c)] = if fixed_a0 { a0 } else { atb[0] };
    a[1][(r, c)] = 0.0;
    a[2][(r, c)] = 0.0;
    for l in 0..nl {
        a[3 + l][(r, c)] = atb[off + l];
    }
}

/// Fit every tabulated node of `gaf.unsteady`; returns the models (to be stored in
/// `gaf.unsteady.models`) and the error report per node.
pub fn fit(gaf: &GafSpec) -> Result<(Vec<RfaModelSpec>, Vec<NodeFitReport>), Error> {
    let u = gaf
        .unsteady
        .as_ref()
        .ok_or_else(|| Error::invalid("gaf.unsteady", "no unsteady section to fit"))?;
    if u.tabulated.is_empty() {
        return Err(Error::invalid(
            "gaf.unsteady.tabulated",
            "no tabulated Q(ik) to fit",
        ));
    }
    let (nr, nc) = (gaf.outputs.len(), gaf.inputs.len());
    let mut data = Vec::new();
    for (i, t) in u.tabulated.iter().enumerate() {
        let p = format!("gaf.unsteady.tabulated[{i}]");
        if i > 0 && !(t.mach > u.tabulated[i - 1].mach) {
            return Err(Error::invalid(
                format!("{p}.mach"),
                "tabulated nodes must be sorted by strictly increasing Mach",
            ));
        }
        let d = tabulated(t, &p)?;
        if d.n_out() != nr || d.n_in() != nc {
            return Err(Error::invalid(
                p,
                format!(
                    "matrices are {} x {}, expected {nr} x {nc} (gaf.outputs x gaf.inputs)",
                    d.n_out(),
                    d.n_in()
                ),
            ));
        }
        data.push(d);
    }
    let k_max = data.iter().map(|d| d.k[d.len() - 1]).fold(0.0, f64::max);
    let f = &u.fit;
    let roots = match &f.lag_roots {
        Some(r) => r.clone(),
        None => auto_lag_roots(k_max, f.lags.unwrap_or(4))
            .map_err(aero_err("gaf.unsteady.fit.lags".into()))?,
    };
    let mut models = Vec::new();
    let mut reports = Vec::new();
    match u.kind {
        RfaKind::Roger => {
            let opts = RogerFitOptions {
                lag_roots: LagRoots::Given(roots.clone()),
                exact_at_zero: f.exact_at_zero.unwrap_or(true),
                match_k: f.match_k,
                weights: f.weights.clone(),
            };
            let rigid: Vec<usize> = gaf
                .inputs
                .iter()
                .enumerate()
                .filter(|(_, n)| {
                    RIGID_COLUMNS.contains(&n.as_str())
                        || n.starts_with("gust_w.")
                        || n.starts_with("gust_v.")
                })
                .map(|(c, _)| c)
                .collect();
            for (i, d) in data.iter().enumerate() {
                let mut fit = fit_roger(d, &opts)
                    .map_err(aero_err(format!("gaf.unsteady.tabulated[{i}]")))?;
                // Rigid-motion columns take no A1/A2 in the time domain (their rates are the
                // p_nd, q_nd, r_nd inputs): zero them and report the error of what is used.
                let mut a: Vec<Mat<f64>> = fit.model.a().to_vec();
                let has = rigid
                    .iter()
                    .any(|&c| (0..nr).any(|r| a[1][(r, c)] != 0.0 || a[2][(r, c)] != 0.0));
                if has {
                    for &c in &rigid {
                        for r in 0..nr {
                            a[1][(r, c)] = 0.0;
                            a[2][(r, c)] = 0.0;
                        }
                    }
                    // Gust columns are fitted again without A1, A2 (a zeroed A1 of a Sears
                    // column is no fit); the rigid-motion columns keep the zeroed fit.
                    for &c in rigid.iter().filter(|&&c| {
                        let n = gaf.inputs[c].as_str();
                        n.starts_with("gust_w.") || n.starts_with("gust_v.")
                    }) {
                        for r in 0..nr {
                            refit_without_rates(d, &opts, &roots, r, c, &mut a);
                        }
                    }
                    let model = flexair_aero::rfa::RogerModel::new(roots.clone(), a.clone())
                        .map_err(aero_err(format!("gaf.unsteady.tabulated[{i}]")))?;
                    fit.report = report(d, |k| model.eval(k));
                }
                models.push(RfaModelSpec {
                    mach: u.tabulated[i].mach,
                    a0: rows(&a[0]),
                    a1: Some(rows(&a[1])),
                    a2: Some(rows(&a[2])),
                    lag_roots: Some(roots.clone()),
                    lag_matrices: Some(a[3..].iter().map(rows).collect()),
                    r: None,
                    d: None,
                    e: None,
                });
                reports.push(NodeFitReport {
                    mach: u.tabulated[i].mach,
                    entry_max_rel: rows(&fit.report.entry_max_rel),
                    max_rel: fit.report.max_rel,
                    rms_rel: fit.report.rms_rel,
                });
            }
        }
        RfaKind::MinimumState => {
            if data.len() > 1 {
                return Err(Error::invalid(
                    "gaf.unsteady.tabulated",
                    "fit-aero fits minimum-state models for one Mach node only (E is fitted per node; interpolation needs a shared E); use kind = \"roger\" or give the shared models directly",
                ));
            }
            let opts = MinStateFitOptions {
                lag_roots: LagRoots::Given(roots.clone()),
                weights: f.weights.clone(),
                exact_at_zero: f.exact_at_zero.unwrap_or(true),
                ..Default::default()
            };
            let fit = fit_minimum_state(&data[0], &opts)
                .map_err(aero_err("gaf.unsteady.tabulated[0]".into()))?;
            let m = &fit.model;
            models.push(RfaModelSpec {
                mach: u.tabulated[0].mach,
                a0: rows(m.a0()),
                a1: Some(rows(m.a1())),
                a2: Some(rows(m.a2())),
                lag_roots: None,
                lag_matrices: None,
                r: Some(m.r().to_vec()),
                d: Some(rows(m.d())),
                e: Some(rows(m.e())),
            });
            reports.push(NodeFitReport {
                mach: u.tabulated[0].mach,
                entry_max_rel: rows(&fit.report.entry_max_rel),
                max_rel: fit.report.max_rel,
                rms_rel: fit.report.rms_rel,
            });
        }
    }
    Ok((models, reports))
}

/// `spec` with `gaf.unsteady.models` fitted to `gaf.unsteady.tabulated` ([`fit`]) and the
/// quasi-steady matrices dropped, and the error report per node: `lags` overrides
/// `gaf.unsteady.fit.lags` (ignored when lag roots are given).
pub fn fit_aircraft(
    spec: &AircraftSpec,
    lags: Option<usize>,
) -> Result<(AircraftSpec, Vec<NodeFitReport>), Error> {
    let mut spec = spec.clone();
    let gaf = spec
        .gaf
        .as_mut()
        .ok_or_else(|| Error::invalid("gaf", "the file has no [gaf] section"))?;
    if let (Some(n), Some(u)) = (lags, gaf.unsteady.as_mut()) {
        u.fit.lags = Some(n);
    }
    let (models, reports) = fit(gaf)?;
    if let Some(u) = gaf.unsteady.as_mut() {
        u.models = models;
    }
    gaf.quasi_steady = None;
    Ok((spec, reports))
}

/// `spec` as the text of an aircraft file in `format`.
pub fn spec_text(spec: &AircraftSpec, format: Format) -> Result<String, Error> {
    match format {
        Format::Yaml => {
            serde_saphyr::to_string(spec).map_err(|e| Error::invalid("output", e.to_string()))
        }
        Format::Toml => toml::to_string(spec).map_err(|e| Error::invalid("output", e.to_string())),
    }
}
