//! Fitting rational function approximations to the tabulated GAFs of an aircraft file
//! (`flexair fit-aero`, and the fit on load of a file with only tabulated Q(ik)). The numerics
//! are in flexair-aero ([`flexair_aero::rfa`], [`flexair_aero::minstate`]); this module
//! converts between the file's spec and those types.
//!
//! Roger: all Mach nodes share the lag roots, so the fitted models can be interpolated. The
//! roots are `fit.lag_roots` when given; else, with `fit.lags`, `lags` roots spaced over the
//! largest fitted reduced frequency (`beta_l = 1.7 k_max (l/(n+1))^2`, the rule before the
//! automatic choice, kept exactly); else (the default) the number of lags (2 to 6) and the
//! roots are chosen automatically ([`flexair_aero::rfa::fit_roger_auto`]: the candidate
//! spacings of every count fitted to every node, scored by the weighted RMS of the
//! norm-relative error over the fitted k, weighted around `fit.focus_k` when given; a count
//! with more lags must lower the score by 20 %, and none is tried once it is at most 1e-3).
//! Minimum-state: E is fitted together with D and differs per node, so `fit-aero` fits
//! minimum-state models for a single Mach node only (several nodes with a shared R and E can be
//! given directly in the file); without `lag_roots` or `lags` it takes 4 spaced roots.
//!
//! Fit range: `fit.k_max` limits the tabulated points the fit uses (the whole table by
//! default); p-k keeps the whole table.
//!
//! [`fit_aircraft`] is `fit-aero` on a spec (Python's `Aircraft.fit_aero`; the CLI command
//! adds the p-k focus and the in-place edit of the file's text) and [`spec_text`] a whole spec
//! as text (both faces).

use crate::error::Error;
use crate::spec::load::Format;
use crate::spec::{AircraftSpec, GafSpec, RfaKind, RfaModelSpec, TabulatedGafSpec};
use faer::Mat;
use flexair_aero::minstate::{MinStateFitOptions, fit_minimum_state};
use flexair_aero::rfa::{
    AutoLagOptions, LagRoots, RogerFitOptions, TabulatedGaf, auto_lag_roots, error_at, fit_roger,
    fit_roger_auto,
};

/// Fit error of one node.
#[derive(Debug, Clone, serde::Serialize)]
pub struct NodeFitReport {
    /// Mach number.
    pub mach: f64,
    /// max_k |Q_fit - Q|_ij(k) / ||Q(k)||_F per entry (rows x cols), over the fitted k.
    pub entry_max_rel: Vec<Vec<f64>>,
    /// Largest entry error.
    pub max_rel: f64,
    /// Overall RMS relative error over the fitted k.
    pub rms_rel: f64,
    /// Lag roots of the fit (Roger: shared by all nodes; minimum-state: -diag(R)).
    pub lag_roots: Vec<f64>,
    /// How they were chosen: `given` (`fit.lag_roots`), `lags` (`fit.lags` spaced roots) or
    /// `automatic`.
    pub lag_choice: &'static str,
    /// Largest tabulated k the fit used (`fit.k_max`, or the table's largest k).
    pub k_fit_max: f64,
    /// The norm-relative error ||Q_fit - Q||_F / ||Q||_F at each focus frequency (`fit.focus_k`
    /// and the ones the caller adds, e.g. the p-k flutter k), Q interpolated by the natural
    /// cubic spline between tabulated points.
    pub focus: Vec<FocusError>,
}

/// The fit error at one reduced frequency.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct FocusError {
    /// Reduced frequency.
    pub k: f64,
    /// ||Q_fit(ik) - Q(ik)||_F / ||Q(ik)||_F.
    pub error: f64,
}

/// The candidates of an automatic lag choice.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AutoChoice {
    /// Candidate lag-root sets tried.
    pub candidates: usize,
    /// The best score per number of lags, `[lags, score]`.
    pub by_count: Vec<(usize, f64)>,
    /// The chosen candidate's score.
    pub score: f64,
}

/// Everything a fit produces: the models (for `gaf.unsteady.models`), the error report per
/// node and, for an automatic lag choice, its candidates.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// One model per tabulated node.
    pub models: Vec<RfaModelSpec>,
    /// One report per node.
    pub reports: Vec<NodeFitReport>,
    /// The automatic choice, if the lags were chosen automatically.
    pub auto: Option<AutoChoice>,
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
/// `gaf.unsteady.models`) and the error report per node ([`fit_with`] without extra focus
/// frequencies).
pub fn fit(gaf: &GafSpec) -> Result<(Vec<RfaModelSpec>, Vec<NodeFitReport>), Error> {
    let o = fit_with(gaf, &[])?;
    Ok((o.models, o.reports))
}

/// The table limited to `k <= k_max` (relative tolerance 1e-12), with the matching weights.
fn limit(d: &TabulatedGaf, w: Option<&Vec<f64>>, k_max: f64) -> (TabulatedGaf, Option<Vec<f64>>) {
    let n = d.k.iter().filter(|&&k| k <= k_max * (1.0 + 1e-12)).count();
    let t = TabulatedGaf {
        k: d.k[..n].to_vec(),
        q: d.q[..n].to_vec(),
    };
    let w = w.map(|w| {
        if w.len() == d.len() {
            w[..n].to_vec()
        } else {
            w.clone() // the fit reports the length mismatch
        }
    });
    (t, w)
}

/// [`fit`], also reporting the error at `extra_focus` (e.g. the flutter k of a p-k solution;
/// they do not steer the automatic choice, `fit.focus_k` does), and the automatic choice.
pub fn fit_with(gaf: &GafSpec, extra_focus: &[f64]) -> Result<FitOutcome, Error> {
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
    let full = data.clone();
    let f = &u.fit;
    // The fitted range.
    let table_k_max = data.iter().map(|d| d.k[d.len() - 1]).fold(0.0, f64::max);
    let k_fit = match f.k_max {
        None => table_k_max,
        Some(km) => {
            let k_min = data.iter().map(|d| d.k[0]).fold(f64::INFINITY, f64::min);
            if !(km.is_finite() && km > 0.0) {
                return Err(Error::invalid(
                    "gaf.unsteady.fit.k_max",
                    format!("must be a finite positive reduced frequency, found {km}"),
                ));
            }
            if km < k_min {
                return Err(Error::invalid(
                    "gaf.unsteady.fit.k_max",
                    format!("{km} is below the smallest tabulated k ({k_min}): nothing to fit"),
                ));
            }
            km.min(table_k_max)
        }
    };
    let mut weights = f.weights.clone();
    if f.k_max.is_some() {
        let mut limited = Vec::with_capacity(data.len());
        for d in &data {
            let (t, w) = limit(d, f.weights.as_ref(), k_fit);
            limited.push(t);
            weights = w;
        }
        data = limited;
    }
    let focus_k = f.focus_k.clone().unwrap_or_default();
    for (i, &k) in focus_k.iter().enumerate() {
        if !(k.is_finite() && k >= 0.0) {
            return Err(Error::invalid(
                format!("gaf.unsteady.fit.focus_k[{i}]"),
                format!("must be a finite reduced frequency >= 0, found {k}"),
            ));
        }
    }
    let mut report_k = focus_k.clone();
    report_k.extend_from_slice(extra_focus);
    let exact_at_zero = f.exact_at_zero.unwrap_or(true);
    let data_k_max = data.iter().map(|d| d.k[d.len() - 1]).fold(0.0, f64::max);
    let mut auto = None;
    let mut auto_fits = None;
    let (roots, lag_choice) = match (&f.lag_roots, f.lags, u.kind) {
        (Some(r), _, _) => (r.clone(), "given"),
        (None, Some(n), _) => (
            auto_lag_roots(data_k_max, n).map_err(aero_err("gaf.unsteady.fit.lags".into()))?,
            "lags",
        ),
        (None, None, RfaKind::MinimumState) => (
            auto_lag_roots(data_k_max, 4).map_err(aero_err("gaf.unsteady.fit".into()))?,
            "lags",
        ),
        (None, None, RfaKind::Roger) => {
            let base = RogerFitOptions {
                lag_roots: LagRoots::Given(vec![]),
                exact_at_zero,
                match_k: f.match_k,
                weights: weights.clone(),
            };
            let a = fit_roger_auto(
                &data,
                &base,
                &AutoLagOptions {
                    focus_k: focus_k.clone(),
                    ..Default::default()
                },
            )
            .map_err(aero_err("gaf.unsteady.tabulated".into()))?;
            auto = Some(AutoChoice {
                candidates: a.candidates,
                by_count: a.by_count.clone(),
                score: a.criterion,
            });
            let roots = a.fits[0].model.lag_roots().to_vec();
            auto_fits = Some(a.fits);
            (roots, "automatic")
        }
    };
    let mut models = Vec::new();
    let mut reports = Vec::new();
    match u.kind {
        RfaKind::Roger => {
            let opts = RogerFitOptions {
                lag_roots: LagRoots::Given(roots.clone()),
                exact_at_zero,
                match_k: f.match_k,
                weights: weights.clone(),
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
                let mut fit = match &auto_fits {
                    Some(fits) => fits[i].clone(),
                    None => fit_roger(d, &opts)
                        .map_err(aero_err(format!("gaf.unsteady.tabulated[{i}]")))?,
                };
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
                let model = flexair_aero::rfa::RogerModel::new(roots.clone(), a.clone())
                    .map_err(aero_err(format!("gaf.unsteady.tabulated[{i}]")))?;
                reports.push(NodeFitReport {
                    mach: u.tabulated[i].mach,
                    entry_max_rel: rows(&fit.report.entry_max_rel),
                    max_rel: fit.report.max_rel,
                    rms_rel: fit.report.rms_rel,
                    lag_roots: roots.clone(),
                    lag_choice,
                    k_fit_max: d.k[d.len() - 1],
                    focus: focus_errors(&full[i], |k| model.eval(k), &report_k),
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
                weights: weights.clone(),
                exact_at_zero,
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
                lag_roots: roots.clone(),
                lag_choice,
                k_fit_max: data[0].k[data[0].len() - 1],
                focus: focus_errors(&full[0], |k| m.eval(k), &report_k),
            });
        }
    }
    Ok(FitOutcome {
        models,
        reports,
        auto,
    })
}

/// The error at each focus frequency against the whole table.
fn focus_errors(
    full: &TabulatedGaf,
    eval: impl FnMut(f64) -> flexair_aero::complex::CMat,
    ks: &[f64],
) -> Vec<FocusError> {
    error_at(full, eval, ks)
        .into_iter()
        .zip(ks)
        .map(|(error, &k)| FocusError { k, error })
        .collect()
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
