//! Roger rational function approximation (RFA) of generalized aerodynamic
//! forces, fitted by least squares from tabulated `Q(ik)`, and its lag-state
//! realisation.
//!
//! # Model
//!
//! In the reduced Laplace variable `s_bar = s b / V` (`b` reference semichord,
//! `V` airspeed; `s_bar = i k` on the frequency axis, `k = omega b / V`):
//!
//! ```text
//! Q(s_bar) = A0 + A1 s_bar + A2 s_bar^2 + sum_{l=1..n_L} A_{l+2} s_bar / (s_bar + beta_l)
//! ```
//!
//! with real `n_out x n_in` matrices `A_i` and lag roots `beta_l > 0`. On the
//! frequency axis, with `s_bar / (s_bar + beta) = (k^2 + i beta k) / (beta^2 + k^2)`,
//!
//! ```text
//! Re Q(ik) = A0 - k^2 A2 + sum_l A_{l+2} k^2      / (beta_l^2 + k^2)
//! Im Q(ik) =      k  A1 + sum_l A_{l+2} beta_l k / (beta_l^2 + k^2)
//! ```
//!
//! # Fit
//!
//! Every entry `(i, j)` is fitted independently, all entries sharing the lag
//! roots; the unknowns of one entry are `x = [A0, A1, A2, A3, ..]_{ij}` (`3 + n_L`
//! reals). Each tabulated `k_m` contributes the two equations above (only the
//! real one at `k = 0`), scaled by `sqrt(w_m)` for optional weights `w_m >= 0`,
//! so that the fit minimises `sum_m w_m |Q_fit(ik_m) - Q(ik_m)|^2` per entry.
//! The design matrix is the same for every entry, so one factorisation serves
//! all of them (multiple right-hand sides).
//!
//! Solver: column-pivoted Householder QR of the (weighted) design matrix
//! (`faer` `ColPivQr::solve_lstsq`), not the normal equations; a numerically
//! rank-deficient design (`|R_nn| <= 1e-13 |R_11|`) is reported as an error.
//!
//! Optional equality constraints (satisfied exactly, by eliminating pivot
//! unknowns with a small Gauss-Jordan step before the least-squares solve):
//!
//! * exact at zero: `A0 = Re Q(0)` (needs a tabulated point at `k = 0`);
//! * exact match at one `k_c` inside the table: `Re Q_fit(ik_c) = Re Q(ik_c)` and
//!   `Im Q_fit(ik_c) = Im Q(ik_c)`, with the tabulated `Q` at a tabulated `k_c` and the
//!   natural cubic spline in `k` of every entry's real and imaginary part between tabulated
//!   points ([`GafSpline`], the interpolation of the p-k method).
//!
//! Automatic lag roots ([`LagRoots::Auto`]): `beta_l = 1.7 k_max (l / (n_L + 1))^2`,
//! `l = 1..n_L`, with `k_max` the largest tabulated reduced frequency: a common
//! rule of thumb that spreads the roots over the tabulated range, denser at low
//! `k` where unsteady lags matter most.
//!
//! Automatic lag choice ([`fit_roger_auto`]): the number of lags and the roots chosen from
//! candidate sets ([`lag_root_candidates`]: quadratic spacings `c k_max (l/(n+1))^2` and
//! geometric spacings, for `n = 2..6`) by the weighted RMS over the tabulated `k` of the
//! norm-relative error `||Q_fit(ik) - Q(ik)||_F / ||Q(ik)||_F` ([`auto_criterion`], weights
//! [`focus_weight`] around optional focus frequencies); a larger `n` must lower that score
//! below [`AUTO_MORE_LAGS_GAIN`] times the current choice's, and none is tried once it is at or
//! below [`AUTO_GOOD_ENOUGH`].
//!
//! # Fit error
//!
//! Per entry: `e_ij = max_m |Q_fit,ij(ik_m) - Q_ij(ik_m)| / ||Q(ik_m)||_F`, relative to the
//! whole matrix at that `k` (the absolute error where the matrix is zero); overall:
//! `rms = sqrt(sum_{ij,m} |Q_fit - Q|^2 / sum_{ij,m} |Q|^2)` (unweighted), and
//! `max = max_ij e_ij`. At given reduced frequencies ([`error_at`]): the norm-relative
//! `||Q_fit(ik) - Q(ik)||_F / ||Q(ik)||_F`, `Q` interpolated by [`GafSpline`] between
//! tabulated points.
//!
//! # Lag-state realisation
//!
//! One lag-state vector `x_l` (size `n_in`) per lag root, driven by the input
//! rate `xi'`:
//!
//! ```text
//! x_l' = -(V/b) beta_l x_l + xi'
//! Q_lag xi  =  sum_l A_{l+2} x_l
//! ```
//!
//! For `xi = xi0 e^{st}`: `x_l = s / (s + (V/b) beta_l) xi = s_bar / (s_bar + beta_l) xi`,
//! so the sum reproduces the lag terms of the RFA exactly. As a state-space
//! system with input `u = xi'` and output `y = sum_l A_{l+2} x_l`
//! ([`LagStateSpace`]): `A = blockdiag(-(V/b) beta_l I)`, `B = [I; I; ..]`,
//! `C = [A3, A4, ..]`, `D = 0`. The aerodynamic generalized force is then
//! `F = q_dyn (A0 xi + (b/V) A1 xi' + (b/V)^2 A2 xi'' + y)`.

use crate::complex::{CMat, all_finite, all_finite_c, solve_complex};
use crate::error::AeroError;
use faer::linalg::solvers::SolveLstsq;
use faer::{Mat, MatRef, c64};

/// Tabulated generalized aerodynamic forces `Q(ik)`.
///
/// `q[m]` is the complex `n_out x n_in` matrix at reduced frequency `k[m]`.
/// Requirements (checked by [`TabulatedGaf::validate`], which every fit calls):
/// at least one point, `k` finite, `k[0] >= 0`, strictly increasing, one matrix
/// per frequency, all of one non-empty shape, all entries finite.
#[derive(Debug, Clone)]
pub struct TabulatedGaf {
    /// Reduced frequencies `k = omega b / V`, strictly increasing, `>= 0`.
    pub k: Vec<f64>,
    /// `Q(ik)`, one complex `n_out x n_in` matrix per `k`.
    pub q: Vec<CMat>,
}

impl TabulatedGaf {
    /// Builds and validates a table.
    ///
    /// # Errors
    /// See [`TabulatedGaf::validate`].
    pub fn new(k: Vec<f64>, q: Vec<CMat>) -> Result<Self, AeroError> {
        let t = Self { k, q };
        t.validate()?;
        Ok(t)
    }

    /// Tabulates `f(k)` at the given reduced frequencies.
    ///
    /// # Errors
    /// See [`TabulatedGaf::validate`].
    pub fn from_fn(k: Vec<f64>, mut f: impl FnMut(f64) -> CMat) -> Result<Self, AeroError> {
        let q = k.iter().map(|&kk| f(kk)).collect();
        Self::new(k, q)
    }

    /// Builds a table from real and imaginary parts.
    ///
    /// # Errors
    /// [`AeroError::LengthMismatch`] / [`AeroError::SizeMismatch`]
    /// if the parts disagree, then see [`TabulatedGaf::validate`].
    pub fn from_parts(k: Vec<f64>, re: &[Mat<f64>], im: &[Mat<f64>]) -> Result<Self, AeroError> {
        if re.len() != im.len() {
            return Err(AeroError::LengthMismatch {
                what: "imaginary parts",
                expected: re.len(),
                found: im.len(),
            });
        }
        let mut q = Vec::with_capacity(re.len());
        for (idx, (r, i)) in re.iter().zip(im.iter()).enumerate() {
            if r.nrows() != i.nrows() || r.ncols() != i.ncols() {
                return Err(AeroError::SizeMismatch {
                    what: "imaginary part",
                    index: idx,
                    expected: (r.nrows(), r.ncols()),
                    found: (i.nrows(), i.ncols()),
                });
            }
            q.push(Mat::from_fn(r.nrows(), r.ncols(), |a, b| {
                c64::new(r[(a, b)], i[(a, b)])
            }));
        }
        Self::new(k, q)
    }

    /// Number of tabulated frequencies.
    pub fn len(&self) -> usize {
        self.k.len()
    }

    /// `true` if there is no tabulated frequency.
    pub fn is_empty(&self) -> bool {
        self.k.is_empty()
    }

    /// Rows of `Q` (generalized forces), 0 if empty.
    pub fn n_out(&self) -> usize {
        self.q.first().map_or(0, |m| m.nrows())
    }

    /// Columns of `Q` (inputs), 0 if empty.
    pub fn n_in(&self) -> usize {
        self.q.first().map_or(0, |m| m.ncols())
    }

    /// Checks the table.
    ///
    /// # Errors
    /// [`AeroError::EmptyData`], [`AeroError::NonFinite`],
    /// [`AeroError::NegativeFrequency`],
    /// [`AeroError::FrequenciesNotIncreasing`],
    /// [`AeroError::LengthMismatch`], [`AeroError::SizeMismatch`].
    pub fn validate(&self) -> Result<(), AeroError> {
        validate_frequencies(&self.k)?;
        if self.q.len() != self.k.len() {
            return Err(AeroError::LengthMismatch {
                what: "GAF matrices (one per reduced frequency)",
                expected: self.k.len(),
                found: self.q.len(),
            });
        }
        let (r, c) = (self.q[0].nrows(), self.q[0].ncols());
        if r == 0 || c == 0 {
            return Err(AeroError::EmptyData { what: "GAF matrix" });
        }
        for (idx, m) in self.q.iter().enumerate() {
            if m.nrows() != r || m.ncols() != c {
                return Err(AeroError::SizeMismatch {
                    what: "GAF matrix",
                    index: idx,
                    expected: (r, c),
                    found: (m.nrows(), m.ncols()),
                });
            }
            if !all_finite_c(m.as_ref()) {
                return Err(AeroError::NonFinite {
                    what: "GAF matrices",
                    index: idx,
                });
            }
        }
        Ok(())
    }
}

/// Checks that `k` is non-empty, finite, non-negative and strictly increasing.
pub(crate) fn validate_frequencies(k: &[f64]) -> Result<(), AeroError> {
    if k.is_empty() {
        return Err(AeroError::EmptyData {
            what: "reduced frequencies",
        });
    }
    for (idx, &v) in k.iter().enumerate() {
        if !v.is_finite() {
            return Err(AeroError::NonFinite {
                what: "reduced frequencies",
                index: idx,
            });
        }
        if v < 0.0 {
            return Err(AeroError::NegativeFrequency {
                index: idx,
                value: v,
            });
        }
        if idx > 0 && v <= k[idx - 1] {
            return Err(AeroError::FrequenciesNotIncreasing {
                index: idx,
                previous: k[idx - 1],
                value: v,
            });
        }
    }
    Ok(())
}

/// Checks lag roots: finite, strictly positive, pairwise distinct
/// (relative difference above 1e-12).
pub fn validate_lag_roots(roots: &[f64]) -> Result<(), AeroError> {
    for (idx, &b) in roots.iter().enumerate() {
        if !(b.is_finite() && b > 0.0) {
            return Err(AeroError::NonPositiveLagRoot {
                index: idx,
                value: b,
            });
        }
    }
    for i in 0..roots.len() {
        for j in (i + 1)..roots.len() {
            if (roots[i] - roots[j]).abs() <= 1e-12 * roots[i].max(roots[j]) {
                return Err(AeroError::DuplicateLagRoot {
                    first: i,
                    second: j,
                    value: roots[i],
                });
            }
        }
    }
    Ok(())
}

/// How the lag roots of a fit are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum LagRoots {
    /// These roots `beta_l > 0` (distinct).
    Given(Vec<f64>),
    /// `count` roots `beta_l = 1.7 k_max (l / (count + 1))^2`, `l = 1..count`.
    Auto {
        /// Number of lag roots.
        count: usize,
    },
}

/// Automatic lag roots `beta_l = 1.7 k_max (l / (n + 1))^2`, `l = 1..n`.
///
/// # Errors
/// [`AeroError::InvalidParameter`] if `k_max` is not finite and positive.
pub fn auto_lag_roots(k_max: f64, n: usize) -> Result<Vec<f64>, AeroError> {
    if !(k_max.is_finite() && k_max > 0.0) {
        return Err(AeroError::InvalidParameter {
            name: "k_max",
            value: k_max,
            reason: "automatic lag roots need a positive largest tabulated reduced frequency",
        });
    }
    let d = (n + 1) as f64;
    Ok((1..=n)
        .map(|l| 1.7 * k_max * (l as f64 / d).powi(2))
        .collect())
}

impl LagRoots {
    /// The roots for a table whose largest reduced frequency is `k_max`, validated.
    ///
    /// # Errors
    /// See [`validate_lag_roots`] and [`auto_lag_roots`].
    pub fn resolve(&self, k_max: f64) -> Result<Vec<f64>, AeroError> {
        let r = match self {
            LagRoots::Given(v) => v.clone(),
            LagRoots::Auto { count } => auto_lag_roots(k_max, *count)?,
        };
        validate_lag_roots(&r)?;
        Ok(r)
    }
}

/// Options of the automatic lag choice ([`fit_roger_auto`]).
#[derive(Debug, Clone, PartialEq)]
pub struct AutoLagOptions {
    /// Fewest lags tried (default 2).
    pub min_lags: usize,
    /// Most lags tried (default 6).
    pub max_lags: usize,
    /// Reduced frequencies where the error matters most (e.g. the flutter `k` of a p-k
    /// solution); empty (the default): every tabulated `k` counts alike.
    pub focus_k: Vec<f64>,
}

impl Default for AutoLagOptions {
    fn default() -> Self {
        Self {
            min_lags: 2,
            max_lags: 6,
            focus_k: Vec::new(),
        }
    }
}

/// Candidate lag-root sets of [`fit_roger_auto`] for `n` lags and a fitted range up to
/// `k_max`: the quadratic spacing `beta_l = c k_max (l / (n + 1))^2` for
/// `c` in [`AUTO_QUADRATIC_SCALES`], and the geometric spacing from `lo k_max` to `hi k_max`
/// for `(lo, hi)` in [`AUTO_GEOMETRIC_SPANS`] (one root: the geometric mean).
pub fn lag_root_candidates(k_max: f64, n: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    if n == 0 {
        return vec![Vec::new()];
    }
    let d = (n + 1) as f64;
    for c in AUTO_QUADRATIC_SCALES {
        out.push(
            (1..=n)
                .map(|l| c * k_max * (l as f64 / d).powi(2))
                .collect(),
        );
    }
    for (lo, hi) in AUTO_GEOMETRIC_SPANS {
        let (lo, hi) = (lo * k_max, hi * k_max);
        out.push(if n == 1 {
            vec![(lo * hi).sqrt()]
        } else {
            (0..n)
                .map(|l| lo * (hi / lo).powf(l as f64 / (n - 1) as f64))
                .collect()
        });
    }
    out
}

/// Scales `c` of the quadratic candidate spacings (1.7 is [`auto_lag_roots`]).
pub const AUTO_QUADRATIC_SCALES: [f64; 5] = [0.6, 1.0, 1.7, 2.5, 3.5];

/// Spans `(lo, hi)` (times the largest fitted `k`) of the geometric candidate spacings.
pub const AUTO_GEOMETRIC_SPANS: [(f64, f64); 4] =
    [(0.02, 0.6), (0.05, 1.0), (0.1, 1.5), (0.2, 2.5)];

/// Relative width of the focus weight around each focus frequency (module docs).
pub const FOCUS_WIDTH: f64 = 0.25;

/// Weight floor of the focus weighting: the error away from every focus frequency still
/// counts this much.
pub const FOCUS_FLOOR: f64 = 0.05;

/// How much better (relative) a candidate with more lags must be to be preferred.
pub const AUTO_MORE_LAGS_GAIN: f64 = 0.8;

/// A score at or below which no more lags are tried (0.1 % RMS norm-relative error).
pub const AUTO_GOOD_ENOUGH: f64 = 1e-3;

/// Weight of the tabulated frequency `k` in the automatic choice: 1 without focus
/// frequencies, else `FOCUS_FLOOR + sum_f exp(-((k - k_f) / (FOCUS_WIDTH max(k_f, dk)))^2 / 2)`
/// with `dk` the smallest non-zero tabulated spacing.
pub fn focus_weight(k: f64, focus: &[f64], dk: f64) -> f64 {
    if focus.is_empty() {
        return 1.0;
    }
    FOCUS_FLOOR
        + focus
            .iter()
            .map(|&f| {
                let w = FOCUS_WIDTH * f.max(dk);
                (-0.5 * ((k - f) / w).powi(2)).exp()
            })
            .sum::<f64>()
}

/// The result of [`fit_roger_auto`].
#[derive(Debug, Clone)]
pub struct AutoLagFit {
    /// The chosen fit of every table (same order), all with the same lag roots.
    pub fits: Vec<RogerFit>,
    /// Its criterion ([`auto_criterion`], RMS over the tables).
    pub criterion: f64,
    /// Number of candidate lag-root sets tried.
    pub candidates: usize,
    /// The best criterion for each number of lags tried, `(lags, criterion)`.
    pub by_count: Vec<(usize, f64)>,
}

/// Weighted RMS of the norm-relative error of `model` over the tabulated `k`
/// ([`focus_weight`]).
pub fn auto_criterion(data: &TabulatedGaf, model: &RogerModel, focus: &[f64]) -> f64 {
    let dk = data
        .k
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let dk = if dk.is_finite() { dk } else { 1.0 };
    let (mut num, mut den) = (0.0, 0.0);
    for (k, q) in data.k.iter().zip(data.q.iter()) {
        let w = focus_weight(*k, focus, dk);
        num += w * norm_relative(&model.eval(*k), q).powi(2);
        den += w;
    }
    if den > 0.0 { (num / den).sqrt() } else { 0.0 }
}

/// Roger fits of one or more tables (Mach nodes) with shared lag roots whose number and
/// values are chosen automatically: every candidate set of [`lag_root_candidates`] (over the
/// largest tabulated `k` of all tables) for `min_lags..=max_lags` lags is fitted to every
/// table with the other settings of `base` (its `lag_roots` is ignored) and scored by
/// [`auto_criterion`] (RMS over the tables). Per number of lags the best-scoring set is kept;
/// more lags are taken only where they lower the score below [`AUTO_MORE_LAGS_GAIN`] times
/// the current choice's, and none are tried once that is at or below [`AUTO_GOOD_ENOUGH`].
/// Candidates that fail to fit (rank-deficient, too few equations) are skipped.
///
/// # Errors
/// [`AeroError::InvalidParameter`] for an inverted lag-count range,
/// [`AeroError::EmptyData`] without tables, [`AeroError::NonFinite`] for a bad focus
/// frequency, the error of the last failed candidate if none fits, table errors.
pub fn fit_roger_auto(
    data: &[TabulatedGaf],
    base: &RogerFitOptions,
    auto: &AutoLagOptions,
) -> Result<AutoLagFit, AeroError> {
    if data.is_empty() {
        return Err(AeroError::EmptyData { what: "GAF tables" });
    }
    for d in data {
        d.validate()?;
    }
    if auto.max_lags < auto.min_lags {
        return Err(AeroError::InvalidParameter {
            name: "max_lags",
            value: auto.max_lags as f64,
            reason: "the automatic lag choice needs max_lags >= min_lags",
        });
    }
    for (idx, &f) in auto.focus_k.iter().enumerate() {
        if !(f.is_finite() && f >= 0.0) {
            return Err(AeroError::NonFinite {
                what: "focus reduced frequencies (finite, >= 0)",
                index: idx,
            });
        }
    }
    let k_max = data.iter().map(|d| d.k[d.len() - 1]).fold(0.0, f64::max);
    let mut best: Option<(Vec<RogerFit>, f64)> = None;
    let mut by_count = Vec::new();
    let mut candidates = 0;
    let mut last_err = None;
    for n in auto.min_lags..=auto.max_lags {
        if best.as_ref().is_some_and(|(_, b)| *b <= AUTO_GOOD_ENOUGH) {
            break;
        }
        let mut best_n: Option<(Vec<RogerFit>, f64)> = None;
        'candidate: for roots in lag_root_candidates(k_max, n) {
            if validate_lag_roots(&roots).is_err() {
                continue;
            }
            candidates += 1;
            let opts = RogerFitOptions {
                lag_roots: LagRoots::Given(roots),
                ..base.clone()
            };
            let mut fits = Vec::with_capacity(data.len());
            let mut c2 = 0.0;
            for d in data {
                match fit_roger(d, &opts) {
                    Ok(f) => {
                        c2 += auto_criterion(d, &f.model, &auto.focus_k).powi(2);
                        fits.push(f);
                    }
                    Err(e) => {
                        last_err = Some(e);
                        continue 'candidate;
                    }
                }
            }
            let c = (c2 / data.len() as f64).sqrt();
            if c.is_finite() && best_n.as_ref().is_none_or(|(_, b)| c < *b) {
                best_n = Some((fits, c));
            }
        }
        if let Some((f, c)) = best_n {
            by_count.push((n, c));
            if best
                .as_ref()
                .is_none_or(|(_, b)| c < AUTO_MORE_LAGS_GAIN * *b)
            {
                best = Some((f, c));
            }
        }
    }
    match best {
        Some((fits, criterion)) => Ok(AutoLagFit {
            fits,
            criterion,
            candidates,
            by_count,
        }),
        None => Err(last_err.unwrap_or(AeroError::EmptyData {
            what: "automatic lag candidates",
        })),
    }
}

/// Options of [`fit_roger`].
#[derive(Debug, Clone, PartialEq)]
pub struct RogerFitOptions {
    /// Lag roots (default: 4 automatic roots).
    pub lag_roots: LagRoots,
    /// Constrain `A0 = Re Q(0)` exactly (needs `k[0] = 0` in the table).
    pub exact_at_zero: bool,
    /// Match `Q(ik_c)` exactly at this reduced frequency (tabulated, or inside the table:
    /// interpolated by [`GafSpline`]).
    pub match_k: Option<f64>,
    /// Weights `w_m >= 0`, one per tabulated frequency (default: all 1).
    pub weights: Option<Vec<f64>>,
}

impl Default for RogerFitOptions {
    fn default() -> Self {
        Self {
            lag_roots: LagRoots::Auto { count: 4 },
            exact_at_zero: false,
            match_k: None,
            weights: None,
        }
    }
}

/// Fit quality of an RFA against tabulated data (definitions in the module docs).
#[derive(Debug, Clone)]
pub struct FitReport {
    /// `max_m |Q_fit - Q|_ij(k_m) / ||Q(k_m)||_F` per entry: the error of each entry relative to
    /// the size of the whole matrix at that k (Frobenius norm), so that numerically zero entries
    /// do not blow it up (an absolute error where the matrix is zero).
    pub entry_max_rel: Mat<f64>,
    /// Largest per-entry error (the same normalisation).
    pub max_rel: f64,
    /// Overall RMS relative error `sqrt(sum |Q_fit - Q|^2 / sum |Q|^2)`.
    pub rms_rel: f64,
}

/// Evaluates the fit error of `eval` (a function of `k`) against `data`.
pub fn fit_report(data: &TabulatedGaf, mut eval: impl FnMut(f64) -> CMat) -> FitReport {
    let (no, ni) = (data.n_out(), data.n_in());
    let mut entry = Mat::<f64>::zeros(no, ni);
    let mut se = 0.0;
    let mut sq = 0.0;
    for (kk, q) in data.k.iter().zip(data.q.iter()) {
        let f = eval(*kk);
        let mut qn2 = 0.0;
        for j in 0..ni {
            for i in 0..no {
                qn2 += q[(i, j)].norm_sqr();
            }
        }
        let scale = if qn2 > 0.0 { qn2.sqrt() } else { 1.0 };
        for j in 0..ni {
            for i in 0..no {
                let e = (f[(i, j)] - q[(i, j)]).norm();
                entry[(i, j)] = entry[(i, j)].max(e / scale);
                se += e * e;
            }
        }
        sq += qn2;
    }
    let mut max_rel: f64 = 0.0;
    for j in 0..ni {
        for i in 0..no {
            max_rel = max_rel.max(entry[(i, j)]);
        }
    }
    let n = (no * ni * data.len()).max(1) as f64;
    let rms_rel = if sq > 0.0 {
        (se / sq).sqrt()
    } else {
        (se / n).sqrt()
    };
    FitReport {
        entry_max_rel: entry,
        max_rel,
        rms_rel,
    }
}

/// Checks per-frequency weights.
pub(crate) fn validate_weights(w: &[f64], n: usize, what: &'static str) -> Result<(), AeroError> {
    if w.len() != n {
        return Err(AeroError::LengthMismatch {
            what,
            expected: n,
            found: w.len(),
        });
    }
    for (idx, &v) in w.iter().enumerate() {
        if !(v.is_finite() && v >= 0.0) {
            return Err(AeroError::InvalidWeight {
                what,
                index: idx,
                value: v,
            });
        }
    }
    Ok(())
}

/// Least-squares solve of `g x = rhs` (column-pivoted QR), with rank check.
pub(crate) fn lstsq(g: MatRef<'_, f64>, rhs: MatRef<'_, f64>) -> Result<Mat<f64>, AeroError> {
    let (m, n) = (g.nrows(), g.ncols());
    if n == 0 {
        return Ok(Mat::zeros(0, rhs.ncols()));
    }
    if m < n {
        return Err(AeroError::Underdetermined {
            unknowns: n,
            equations: m,
        });
    }
    if !all_finite(g) || !all_finite(rhs) {
        return Err(AeroError::NonFinite {
            what: "least-squares system",
            index: 0,
        });
    }
    let qr = g.col_piv_qr();
    let r = qr.R();
    let d0 = r[(0, 0)].abs();
    let dn = r[(n - 1, n - 1)].abs();
    if d0 == 0.0 || dn <= 1e-13 * d0 {
        return Err(AeroError::Singular {
            what: "least-squares design matrix (rank deficient: check lag roots, weights and frequencies)",
        });
    }
    let x = qr.solve_lstsq(rhs);
    if !all_finite(x.as_ref()) {
        return Err(AeroError::Singular {
            what: "least-squares design matrix",
        });
    }
    Ok(x)
}

/// Result of eliminating equality constraints `c x = e` (`p` rows):
/// `x_P = t - tmat x_F` for pivot unknowns `P`, free unknowns `F`.
struct Elimination {
    pivots: Vec<usize>,
    free: Vec<usize>,
    /// `p x n_free`
    tmat: Mat<f64>,
    /// `p x n_rhs`
    t: Mat<f64>,
}

/// Gauss-Jordan elimination with complete pivoting on the small constraint system.
fn eliminate(c: &Mat<f64>, e: &Mat<f64>) -> Result<Elimination, AeroError> {
    let (p, n) = (c.nrows(), c.ncols());
    let nr = e.ncols();
    let mut a = c.clone();
    let mut b = e.clone();
    let mut pivots = Vec::with_capacity(p);
    let mut used = vec![false; n];
    let scale = (0..n)
        .flat_map(|j| (0..p).map(move |i| (i, j)))
        .fold(0.0_f64, |s, (i, j)| s.max(c[(i, j)].abs()));
    for row in 0..p {
        // pivot: largest entry in remaining rows and unused columns
        let mut best = (0.0, row, 0);
        for i in row..p {
            for j in 0..n {
                if !used[j] && a[(i, j)].abs() > best.0 {
                    best = (a[(i, j)].abs(), i, j);
                }
            }
        }
        if best.0 <= 1e-13 * scale.max(f64::MIN_POSITIVE) {
            return Err(AeroError::Singular {
                what: "equality constraints (redundant exact-at-zero / exact-match conditions)",
            });
        }
        let (_, pi, pj) = best;
        // swap rows pi and row
        if pi != row {
            for j in 0..n {
                let tmp = a[(row, j)];
                a[(row, j)] = a[(pi, j)];
                a[(pi, j)] = tmp;
            }
            for j in 0..nr {
                let tmp = b[(row, j)];
                b[(row, j)] = b[(pi, j)];
                b[(pi, j)] = tmp;
            }
        }
        let piv = a[(row, pj)];
        for j in 0..n {
            a[(row, j)] /= piv;
        }
        for j in 0..nr {
            b[(row, j)] /= piv;
        }
        for i in 0..p {
            if i != row {
                let f = a[(i, pj)];
                if f != 0.0 {
                    for j in 0..n {
                        let v = a[(row, j)];
                        a[(i, j)] -= f * v;
                    }
                    for j in 0..nr {
                        let v = b[(row, j)];
                        b[(i, j)] -= f * v;
                    }
                }
            }
        }
        used[pj] = true;
        pivots.push(pj);
    }
    let free: Vec<usize> = (0..n).filter(|j| !used[*j]).collect();
    let tmat = Mat::from_fn(p, free.len(), |i, f| a[(i, free[f])]);
    Ok(Elimination {
        pivots,
        free,
        tmat,
        t: b,
    })
}

/// Solves `min ||g x - d||` subject to `c x = e` (column by column of `d`, `e`).
pub(crate) fn constrained_lstsq(
    g: &Mat<f64>,
    d: &Mat<f64>,
    c: &Mat<f64>,
    e: &Mat<f64>,
) -> Result<Mat<f64>, AeroError> {
    let n = g.ncols();
    let nr = d.ncols();
    if c.nrows() == 0 {
        return lstsq(g.as_ref(), d.as_ref());
    }
    let el = eliminate(c, e)?;
    let p = el.pivots.len();
    let nf = el.free.len();
    // g x = g_P x_P + g_F x_F = g_P t + (g_F - g_P T) x_F
    let m = g.nrows();
    let gf = Mat::from_fn(m, nf, |i, f| {
        let mut v = g[(i, el.free[f])];
        for r in 0..p {
            v -= g[(i, el.pivots[r])] * el.tmat[(r, f)];
        }
        v
    });
    let rhs = Mat::from_fn(m, nr, |i, col| {
        let mut v = d[(i, col)];
        for r in 0..p {
            v -= g[(i, el.pivots[r])] * el.t[(r, col)];
        }
        v
    });
    let xf = lstsq(gf.as_ref(), rhs.as_ref())?;
    let mut x = Mat::<f64>::zeros(n, nr);
    for col in 0..nr {
        for f in 0..nf {
            x[(el.free[f], col)] = xf[(f, col)];
        }
        for r in 0..p {
            let mut v = el.t[(r, col)];
            for f in 0..nf {
                v -= el.tmat[(r, f)] * xf[(f, col)];
            }
            x[(el.pivots[r], col)] = v;
        }
    }
    Ok(x)
}

/// Design-matrix row values (real row, imaginary row) of the Roger basis at `k`.
fn roger_basis(k: f64, roots: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = 3 + roots.len();
    let mut re = vec![0.0; n];
    let mut im = vec![0.0; n];
    re[0] = 1.0;
    im[1] = k;
    re[2] = -k * k;
    for (l, &b) in roots.iter().enumerate() {
        let den = b * b + k * k;
        re[3 + l] = k * k / den;
        im[3 + l] = b * k / den;
    }
    (re, im)
}

/// Index of the tabulated frequency equal to `kc` (relative tolerance 1e-12), if any.
pub(crate) fn find_tabulated(k: &[f64], kc: f64) -> Option<usize> {
    k.iter()
        .position(|&v| (v - kc).abs() <= 1e-12 * kc.abs().max(1.0))
}

/// `Q(ik_c)` for an exact match at `kc`: the tabulated matrix at a tabulated `k` (relative
/// tolerance 1e-12; the tabulated `k` is returned), the natural cubic spline
/// ([`GafSpline`]) between tabulated points.
///
/// # Errors
/// [`AeroError::MatchFrequencyOutOfRange`] if `kc` is not finite or lies outside the table.
pub fn match_value(data: &TabulatedGaf, kc: f64) -> Result<(f64, CMat), AeroError> {
    let (k_min, k_max) = (data.k[0], data.k[data.len() - 1]);
    if kc.is_finite()
        && let Some(idx) = find_tabulated(&data.k, kc)
    {
        return Ok((data.k[idx], data.q[idx].clone()));
    }
    if !(kc.is_finite() && kc >= k_min && kc <= k_max) {
        return Err(AeroError::MatchFrequencyOutOfRange {
            k: kc,
            k_min,
            k_max,
        });
    }
    Ok((kc, GafSpline::new(data).eval(kc)))
}

/// Interpolation of a table between its reduced frequencies: a natural cubic spline in `k`
/// ([`crate::spline`]) through the real and, separately, the imaginary part of every entry
/// (the interpolation of the p-k method), continued linearly outside the table.
#[derive(Debug, Clone)]
pub struct GafSpline {
    k: Vec<f64>,
    n_out: usize,
    n_in: usize,
    /// Real parts of entry `e = j * n_out + i` at every k, then the imaginary parts.
    values: Vec<Vec<f64>>,
    /// Second derivatives of the splines, same layout.
    second: Vec<Vec<f64>>,
}

impl GafSpline {
    /// The splines of a (validated) table.
    pub fn new(data: &TabulatedGaf) -> Self {
        let (no, ni) = (data.n_out(), data.n_in());
        let ne = no * ni;
        let mut values = vec![Vec::with_capacity(data.len()); 2 * ne];
        for q in &data.q {
            for j in 0..ni {
                for i in 0..no {
                    values[j * no + i].push(q[(i, j)].re);
                    values[ne + j * no + i].push(q[(i, j)].im);
                }
            }
        }
        let second = values
            .iter()
            .map(|y| crate::spline::natural_second(&data.k, y))
            .collect();
        Self {
            k: data.k.clone(),
            n_out: no,
            n_in: ni,
            values,
            second,
        }
    }

    /// Interpolated `Q(ik)`.
    pub fn eval(&self, k: f64) -> CMat {
        let (no, ne) = (self.n_out, self.n_out * self.n_in);
        let f = |e: usize| crate::spline::eval(&self.k, &self.values[e], &self.second[e], k);
        Mat::from_fn(no, self.n_in, |i, j| {
            let e = j * no + i;
            c64::new(f(e), f(ne + e))
        })
    }
}

/// Norm-relative error of `eval` (a function of `k`) against the table at each of `ks`:
/// `||Q_fit(ik) - Q(ik)||_F / ||Q(ik)||_F` (the absolute error where `Q(ik) = 0`), `Q(ik)`
/// interpolated by [`GafSpline`] between the tabulated points (exact at them).
pub fn error_at(data: &TabulatedGaf, mut eval: impl FnMut(f64) -> CMat, ks: &[f64]) -> Vec<f64> {
    let sp = GafSpline::new(data);
    ks.iter()
        .map(|&k| {
            let q = match find_tabulated(&data.k, k) {
                Some(idx) => data.q[idx].clone(),
                None => sp.eval(k),
            };
            norm_relative(&eval(k), &q)
        })
        .collect()
}

/// `||f - q||_F / ||q||_F` (the absolute error if `q = 0`).
fn norm_relative(f: &CMat, q: &CMat) -> f64 {
    let (mut e2, mut q2) = (0.0, 0.0);
    for j in 0..q.ncols() {
        for i in 0..q.nrows() {
            e2 += (f[(i, j)] - q[(i, j)]).norm_sqr();
            q2 += q[(i, j)].norm_sqr();
        }
    }
    if q2 > 0.0 {
        (e2 / q2).sqrt()
    } else {
        e2.sqrt()
    }
}

/// A Roger RFA `Q(s_bar) = A0 + A1 s_bar + A2 s_bar^2 + sum_l A_{l+2} s_bar/(s_bar + beta_l)`.
#[derive(Debug, Clone)]
pub struct RogerModel {
    lag_roots: Vec<f64>,
    a: Vec<Mat<f64>>,
}

impl RogerModel {
    /// Builds a model from lag roots `beta_l` and matrices `[A0, A1, A2, A3, ..]`
    /// (`3 + n_L` real matrices of one shape).
    ///
    /// # Errors
    /// Lag-root errors (see [`validate_lag_roots`]),
    /// [`AeroError::LengthMismatch`] for a wrong number of matrices,
    /// [`AeroError::SizeMismatch`], [`AeroError::EmptyData`],
    /// [`AeroError::NonFinite`].
    pub fn new(lag_roots: Vec<f64>, a: Vec<Mat<f64>>) -> Result<Self, AeroError> {
        validate_lag_roots(&lag_roots)?;
        if a.len() != 3 + lag_roots.len() {
            return Err(AeroError::LengthMismatch {
                what: "Roger coefficient matrices (3 + number of lag roots)",
                expected: 3 + lag_roots.len(),
                found: a.len(),
            });
        }
        let (r, c) = (a[0].nrows(), a[0].ncols());
        if r == 0 || c == 0 {
            return Err(AeroError::EmptyData {
                what: "Roger coefficient matrix",
            });
        }
        for (idx, m) in a.iter().enumerate() {
            if m.nrows() != r || m.ncols() != c {
                return Err(AeroError::SizeMismatch {
                    what: "Roger coefficient matrix",
                    index: idx,
                    expected: (r, c),
                    found: (m.nrows(), m.ncols()),
                });
            }
            if !all_finite(m.as_ref()) {
                return Err(AeroError::NonFinite {
                    what: "Roger coefficient matrices",
                    index: idx,
                });
            }
        }
        Ok(Self { lag_roots, a })
    }

    /// Lag roots `beta_l`.
    pub fn lag_roots(&self) -> &[f64] {
        &self.lag_roots
    }

    /// Coefficient matrices `[A0, A1, A2, A3, ..]`.
    pub fn a(&self) -> &[Mat<f64>] {
        &self.a
    }

    /// Number of rows (generalized forces).
    pub fn n_out(&self) -> usize {
        self.a[0].nrows()
    }

    /// Number of columns (inputs).
    pub fn n_in(&self) -> usize {
        self.a[0].ncols()
    }

    /// `Q(s_bar)` at a complex reduced Laplace variable. Infinite/NaN at a pole
    /// `s_bar = -beta_l` (never panics).
    pub fn eval_s(&self, s: c64) -> CMat {
        let mut f = vec![c64::new(1.0, 0.0), s, s * s];
        for &b in &self.lag_roots {
            f.push(s / (s + b));
        }
        Mat::from_fn(self.n_out(), self.n_in(), |i, j| {
            let mut v = c64::new(0.0, 0.0);
            for (m, fm) in self.a.iter().zip(f.iter()) {
                v += *fm * m[(i, j)];
            }
            v
        })
    }

    /// `Q(ik)` at reduced frequency `k`.
    pub fn eval(&self, k: f64) -> CMat {
        self.eval_s(c64::new(0.0, k))
    }

    /// The lag dynamics as a state-space system at airspeed `v` and reference
    /// semichord `b` (see the module docs): input `xi'`, output
    /// `sum_l A_{l+2} x_l`, state `[x_1; ..; x_nL]`.
    ///
    /// # Errors
    /// [`AeroError::InvalidParameter`] unless `v` and `b` are finite and positive.
    pub fn lag_state_space(&self, v: f64, b: f64) -> Result<LagStateSpace, AeroError> {
        check_speed_and_length(v, b)?;
        let (no, ni) = (self.n_out(), self.n_in());
        let nl = self.lag_roots.len();
        let ns = ni * nl;
        let mut a = Mat::<f64>::zeros(ns, ns);
        let mut bm = Mat::<f64>::zeros(ns, ni);
        let mut c = Mat::<f64>::zeros(no, ns);
        for (l, &beta) in self.lag_roots.iter().enumerate() {
            for j in 0..ni {
                let s = l * ni + j;
                a[(s, s)] = -(v / b) * beta;
                bm[(s, j)] = 1.0;
                for i in 0..no {
                    c[(i, s)] = self.a[3 + l][(i, j)];
                }
            }
        }
        Ok(LagStateSpace {
            a,
            b: bm,
            c,
            d: Mat::zeros(no, ni),
        })
    }
}

/// Checks an airspeed and a reference length.
pub(crate) fn check_speed_and_length(v: f64, b: f64) -> Result<(), AeroError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(AeroError::InvalidParameter {
            name: "airspeed V",
            value: v,
            reason: "must be finite and positive",
        });
    }
    if !(b.is_finite() && b > 0.0) {
        return Err(AeroError::InvalidParameter {
            name: "reference semichord b",
            value: b,
            reason: "must be finite and positive",
        });
    }
    Ok(())
}

/// Lag dynamics of an RFA as a linear system `x' = A x + B u`, `y = C x + D u`,
/// with input `u = xi'` (time derivative of the aerodynamic inputs) and output
/// `y` the lag part of `Q xi` (nondimensional: the force is `q_dyn y`).
#[derive(Debug, Clone)]
pub struct LagStateSpace {
    /// State matrix.
    pub a: Mat<f64>,
    /// Input matrix (input `xi'`).
    pub b: Mat<f64>,
    /// Output matrix.
    pub c: Mat<f64>,
    /// Feed-through (zero for Roger and minimum-state).
    pub d: Mat<f64>,
}

impl LagStateSpace {
    /// Number of lag states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Checks that the matrices are consistent: `A` square `n x n`, `B` `n x n_in`,
    /// `C` `n_out x n`, `D` `n_out x n_in`, all finite.
    ///
    /// # Errors
    /// [`AeroError::SizeMismatch`], [`AeroError::NonFinite`].
    pub fn validate(&self, n_out: usize, n_in: usize) -> Result<(), AeroError> {
        let n = self.a.nrows();
        let checks: [(&'static str, &Mat<f64>, (usize, usize)); 4] = [
            ("lag state matrix A", &self.a, (n, n)),
            ("lag input matrix B", &self.b, (n, n_in)),
            ("lag output matrix C", &self.c, (n_out, n)),
            ("lag feed-through D", &self.d, (n_out, n_in)),
        ];
        for (what, m, shape) in checks {
            if (m.nrows(), m.ncols()) != shape {
                return Err(AeroError::SizeMismatch {
                    what,
                    index: 0,
                    expected: shape,
                    found: (m.nrows(), m.ncols()),
                });
            }
            if !all_finite(m.as_ref()) {
                return Err(AeroError::NonFinite { what, index: 0 });
            }
        }
        Ok(())
    }

    /// Transfer matrix from `xi` to `y` at the (dimensional) Laplace variable
    /// `s`: `G(s) = (C (sI - A)^-1 B + D) s` (the factor `s` because the input is `xi'`).
    ///
    /// # Errors
    /// [`AeroError::Singular`] if `s` is an eigenvalue of `A`; shape
    /// errors as [`LagStateSpace::validate`].
    pub fn transfer(&self, s: c64) -> Result<CMat, AeroError> {
        self.validate(self.c.nrows(), self.b.ncols())?;
        let n = self.n_states();
        let m = Mat::from_fn(n, n, |i, j| {
            let d = if i == j { s } else { c64::new(0.0, 0.0) };
            d - self.a[(i, j)]
        });
        let bc = Mat::from_fn(n, self.b.ncols(), |i, j| c64::new(self.b[(i, j)], 0.0));
        let x = solve_complex(m.as_ref(), bc.as_ref(), "sI - A of the lag dynamics")?;
        let (no, ni) = (self.c.nrows(), self.b.ncols());
        Ok(Mat::from_fn(no, ni, |i, j| {
            let mut v = c64::new(self.d[(i, j)], 0.0);
            for r in 0..n {
                v += x[(r, j)] * self.c[(i, r)];
            }
            v * s
        }))
    }
}

/// A rational aerodynamic model that can be embedded in a time-domain system:
/// `Q(s_bar) xi = A0 xi + A1 s_bar xi + A2 s_bar^2 xi + (lag part)`, the lag part
/// realised by [`RationalAero::lag_state_space`].
pub trait RationalAero {
    /// Number of rows (generalized forces).
    fn n_out(&self) -> usize;
    /// Number of columns (inputs).
    fn n_in(&self) -> usize;
    /// `A0` (stiffness-like).
    fn a0(&self) -> &Mat<f64>;
    /// `A1` (damping-like, multiplies `s_bar`).
    fn a1(&self) -> &Mat<f64>;
    /// `A2` (apparent mass, multiplies `s_bar^2`).
    fn a2(&self) -> &Mat<f64>;
    /// `Q(s_bar)` at a complex reduced Laplace variable.
    fn eval_s(&self, s_bar: c64) -> CMat;
    /// Lag dynamics at airspeed `v` and semichord `b`.
    ///
    /// # Errors
    /// [`AeroError::InvalidParameter`] for non-positive `v`, `b`.
    fn lag_state_space(&self, v: f64, b: f64) -> Result<LagStateSpace, AeroError>;
}

impl RationalAero for RogerModel {
    fn n_out(&self) -> usize {
        RogerModel::n_out(self)
    }
    fn n_in(&self) -> usize {
        RogerModel::n_in(self)
    }
    fn a0(&self) -> &Mat<f64> {
        &self.a[0]
    }
    fn a1(&self) -> &Mat<f64> {
        &self.a[1]
    }
    fn a2(&self) -> &Mat<f64> {
        &self.a[2]
    }
    fn eval_s(&self, s_bar: c64) -> CMat {
        RogerModel::eval_s(self, s_bar)
    }
    fn lag_state_space(&self, v: f64, b: f64) -> Result<LagStateSpace, AeroError> {
        RogerModel::lag_state_space(self, v, b)
    }
}

/// A fitted Roger model and its fit error.
#[derive(Debug, Clone)]
pub struct RogerFit {
    /// The model.
    pub model: RogerModel,
    /// Fit error against the data (module docs).
    pub report: FitReport,
}

/// Fits a Roger RFA to tabulated `Q(ik)` (least squares per entry, shared lag
/// roots, optional constraints and weights: see the module docs).
///
/// # Errors
/// Table errors ([`TabulatedGaf::validate`]), lag-root errors,
/// [`AeroError::InvalidWeight`], [`AeroError::LengthMismatch`]
/// (weights), [`AeroError::ZeroFrequencyMissing`],
/// [`AeroError::MatchFrequencyOutOfRange`],
/// [`AeroError::Underdetermined`], [`AeroError::Singular`].
pub fn fit_roger(data: &TabulatedGaf, options: &RogerFitOptions) -> Result<RogerFit, AeroError> {
    data.validate()?;
    let nk = data.len();
    let k_max = data.k[nk - 1];
    let roots = options.lag_roots.resolve(k_max)?;
    let weights = match &options.weights {
        Some(w) => {
            validate_weights(w, nk, "weights (one per reduced frequency)")?;
            w.clone()
        }
        None => vec![1.0; nk],
    };
    let nc = 3 + roots.len();
    let (no, ni) = (data.n_out(), data.n_in());
    let nrhs = no * ni;

    // Count independent equations (k = 0 gives one, others two; zero weight none).
    let equations: usize = data
        .k
        .iter()
        .zip(weights.iter())
        .map(|(&k, &w)| {
            if w == 0.0 {
                0
            } else if k == 0.0 {
                1
            } else {
                2
            }
        })
        .sum();

    // Constraints.
    let mut c_rows: Vec<Vec<f64>> = Vec::new();
    let mut e_rows: Vec<Vec<f64>> = Vec::new();
    let entry = |m: &CMat, part_im: bool| -> Vec<f64> {
        let mut v = Vec::with_capacity(nrhs);
        for j in 0..ni {
            for i in 0..no {
                v.push(if part_im { m[(i, j)].im } else { m[(i, j)].re });
            }
        }
        v
    };
    let mut zero_constrained = false;
    if options.exact_at_zero {
        if data.k[0] != 0.0 {
            return Err(AeroError::ZeroFrequencyMissing { first_k: data.k[0] });
        }
        let mut row = vec![0.0; nc];
        row[0] = 1.0;
        c_rows.push(row);
        e_rows.push(entry(&data.q[0], false));
        zero_constrained = true;
    }
    if let Some(kc) = options.match_k {
        let (kk, qc) = match_value(data, kc)?;
        let (re, im) = roger_basis(kk, &roots);
        if kk == 0.0 {
            if !zero_constrained {
                c_rows.push(re);
                e_rows.push(entry(&qc, false));
            }
        } else {
            c_rows.push(re);
            e_rows.push(entry(&qc, false));
            c_rows.push(im);
            e_rows.push(entry(&qc, true));
        }
    }
    let total_equations = equations.max(c_rows.len());
    if total_equations < nc {
        return Err(AeroError::Underdetermined {
            unknowns: nc,
            equations: total_equations,
        });
    }

    // Weighted design matrix and right-hand sides.
    let mut g = Mat::<f64>::zeros(2 * nk, nc);
    let mut d = Mat::<f64>::zeros(2 * nk, nrhs);
    for (m, (&k, q)) in data.k.iter().zip(data.q.iter()).enumerate() {
        let sw = weights[m].sqrt();
        let (re, im) = roger_basis(k, &roots);
        for c in 0..nc {
            g[(2 * m, c)] = sw * re[c];
            g[(2 * m + 1, c)] = sw * im[c];
        }
        for j in 0..ni {
            for i in 0..no {
                let col = j * no + i;
                d[(2 * m, col)] = sw * q[(i, j)].re;
                d[(2 * m + 1, col)] = sw * q[(i, j)].im;
            }
        }
    }
    let p = c_rows.len();
    let cmat = Mat::from_fn(p, nc, |r, c| c_rows[r][c]);
    let emat = Mat::from_fn(p, nrhs, |r, c| e_rows[r][c]);
    let x = constrained_lstsq(&g, &d, &cmat, &emat)?;

    let a: Vec<Mat<f64>> = (0..nc)
        .map(|c| Mat::from_fn(no, ni, |i, j| x[(c, j * no + i)]))
        .collect();
    let model = RogerModel::new(roots, a)?;
    let report = fit_report(data, |k| model.eval(k));
    Ok(RogerFit { model, report })
}
