//! `[gaf]`: generalized aerodynamic forces, quasi-steady or unsteady (Roger or minimum-state
//! models per Mach node), checked against the row and column rules, with truncated modes
//! removed and the lag states added (docs/physics.md, *Generalized aerodynamic forces*).

use super::convert::matrix;
use super::{Ctx, Layouts};
use crate::model::{Gaf, GafCol, GafNode, GafRow, Lag, StateRole, Structure, Zones};
use crate::spec::{GafSpec, RfaKind, RfaModelSpec, SurfaceSpec, UnsteadySpec};
use flexair_aero::kernel::Dense;
use std::collections::BTreeSet;

/// One node before truncation: A0, A1, A2 (rows x cols of the file) and the lag block
/// (Roger: the lag matrices one after the other; minimum-state: D).
struct RawNode {
    mach: f64,
    a: [Vec<f64>; 3],
    lag: Vec<f64>,
}

/// Rows and columns resolved against the modes and surfaces (None: a truncated mode).
struct Axes<'a> {
    g: &'a GafSpec,
    rows: Vec<Option<GafRow>>,
    cols: Vec<Option<GafCol>>,
}

impl Axes<'_> {
    fn nr(&self) -> usize {
        self.g.outputs.len()
    }
    fn nc(&self) -> usize {
        self.g.inputs.len()
    }
    fn rigid_row(&self, r: usize) -> bool {
        matches!(self.rows[r], Some(GafRow::Force(_) | GafRow::Moment(_)))
    }
    fn rigid_col(&self, c: usize) -> bool {
        matches!(
            self.cols[c],
            Some(
                GafCol::Alpha
                    | GafCol::Beta
                    | GafCol::PNd
                    | GafCol::QNd
                    | GafCol::RNd
                    | GafCol::GustW(_)
                    | GafCol::GustV(_)
            )
        )
    }
    fn control_col(&self, c: usize) -> bool {
        matches!(self.cols[c], Some(GafCol::Surface(_)))
    }

    /// The RR block belongs to the build-up; rigid-motion columns take no A1/A2 (`k` the
    /// matrix index, `lag` for lag matrices).
    fn check_rules(&self, cx: &mut Ctx, path: &str, k: usize, m: &[f64], ncols: usize, lag: bool) {
        let (nr, nc, g) = (self.nr(), self.nc(), self.g);
        for r in 0..nr {
            for c in 0..ncols.min(nc) {
                let v = m[r * ncols + c];
                if v == 0.0 {
                    continue;
                }
                if self.rigid_row(r) && (self.rigid_col(c) || self.control_col(c)) {
                    cx.err(
                        format!("{path}[{r}][{c}]"),
                        format!("rigid-force row `{}` x rigid/control input `{}` is the RR part: it belongs in the coefficient build-up (aero), not in the GAF; expected 0", g.outputs[r], g.inputs[c]),
                    );
                } else if !lag && k > 0 && self.rigid_col(c) {
                    cx.err(
                        format!("{path}[{r}][{c}]"),
                        if matches!(self.cols[c], Some(GafCol::GustW(_) | GafCol::GustV(_))) {
                            format!("gust input `{}` enters through A0 (and lag terms) only (the time domain has no gust rates); expected 0", g.inputs[c])
                        } else {
                            format!("rigid-motion input `{}` enters through A0 (and lag terms) only (its rates are inputs p_nd, q_nd, r_nd); expected 0", g.inputs[c])
                        },
                    );
                }
            }
        }
    }

    /// A0, A1 (default 0) and A2 (default 0) at `p` with their rules.
    fn matrices(
        &self,
        cx: &mut Ctx,
        p: &str,
        a0: &[Vec<f64>],
        a1: Option<&Vec<Vec<f64>>>,
        a2: Option<&Vec<Vec<f64>>>,
    ) -> Option<[Vec<f64>; 3]> {
        let (nr, nc) = (self.nr(), self.nc());
        let a0 = matrix(cx, &format!("{p}.a0"), a0, nr, nc);
        let a1 = a1
            .map(|m| matrix(cx, &format!("{p}.a1"), m, nr, nc))
            .unwrap_or(Some(vec![0.0; nr * nc]));
        let a2 = a2
            .map(|m| matrix(cx, &format!("{p}.a2"), m, nr, nc))
            .unwrap_or(Some(vec![0.0; nr * nc]));
        let (Some(a0), Some(a1), Some(a2)) = (a0, a1, a2) else {
            return None;
        };
        for (k, m) in [&a0, &a1, &a2].iter().enumerate() {
            self.check_rules(cx, &format!("{p}.a{k}"), k, m, nc, false);
        }
        Some([a0, a1, a2])
    }
}

/// Resolve rows and columns; truncated modes are dropped (None), unknown names are errors.
fn axes<'a>(
    cx: &mut Ctx,
    g: &'a GafSpec,
    st: &Structure,
    surfaces: &[&str],
    zones: &Zones,
) -> Axes<'a> {
    let mode_names = st.modes.iter().map(|m| m.name.as_str()).collect::<Vec<_>>();
    let truncated = &st.truncated;
    let mut rows: Vec<Option<GafRow>> = Vec::new();
    let mut seen = BTreeSet::new();
    for (i, r) in g.outputs.iter().enumerate() {
        if !seen.insert(r.as_str()) {
            cx.err(
                format!("gaf.outputs[{i}]"),
                format!("duplicate output `{r}`"),
            );
        }
        let row = match r.as_str() {
            "fx" => Some(GafRow::Force(0)),
            "fy" => Some(GafRow::Force(1)),
            "fz" => Some(GafRow::Force(2)),
            "mx" => Some(GafRow::Moment(0)),
            "my" => Some(GafRow::Moment(1)),
            "mz" => Some(GafRow::Moment(2)),
            n => match mode_names.iter().position(|m| *m == n) {
                Some(k) => Some(GafRow::Mode(k)),
                None if truncated.iter().any(|t| t == n) => None,
                None => {
                    cx.err(format!("gaf.outputs[{i}]"), format!("unknown output `{n}`; expected fx, fy, fz, mx, my, mz or a mode name ({})", mode_names.join(", ")));
                    None
                }
            },
        };
        rows.push(row);
    }
    let mut cols: Vec<Option<GafCol>> = Vec::new();
    let mut seen = BTreeSet::new();
    for (i, c) in g.inputs.iter().enumerate() {
        if !seen.insert(c.as_str()) {
            cx.err(format!("gaf.inputs[{i}]"), format!("duplicate input `{c}`"));
        }
        let col = match c.as_str() {
            "alpha" => Some(GafCol::Alpha),
            "beta" => Some(GafCol::Beta),
            "p_nd" => Some(GafCol::PNd),
            "q_nd" => Some(GafCol::QNd),
            "r_nd" => Some(GafCol::RNd),
            n if n.starts_with("gust_w.") || n.starts_with("gust_v.") => {
                let zone = &n[7..];
                match zones.zones.iter().position(|z| z.name == zone) {
                    Some(z) if n.starts_with("gust_w.") => Some(GafCol::GustW(z)),
                    Some(z) => Some(GafCol::GustV(z)),
                    None => {
                        let names: Vec<&str> =
                            zones.zones.iter().map(|z| z.name.as_str()).collect();
                        let known = if names.is_empty() {
                            "the aircraft declares no zones ([[aero.zones]]; without zones the gust enters through `alpha` and `beta`)".to_string()
                        } else {
                            format!(
                                "expected one of the zones of aero.zones: {}",
                                names.join(", ")
                            )
                        };
                        cx.err(
                            format!("gaf.inputs[{i}]"),
                            format!("gust column `{n}` names an unknown zone `{zone}`; {known}"),
                        );
                        None
                    }
                }
            }
            n => {
                if let Some(k) = surfaces.iter().position(|s| *s == n) {
                    Some(GafCol::Surface(k))
                } else if let Some(k) = mode_names.iter().position(|m| *m == n) {
                    Some(GafCol::Mode(k))
                } else if truncated.iter().any(|t| t == n) {
                    None
                } else {
                    cx.err(format!("gaf.inputs[{i}]"), format!("unknown input `{n}`; expected alpha, beta, p_nd, q_nd, r_nd, a surface ({}) or a mode ({})", surfaces.join(", "), mode_names.join(", ")));
                    None
                }
            }
        };
        cols.push(col);
    }
    Axes { g, rows, cols }
}

/// Tabulated data (used by fit-aero and p-k) is checked here so that bad tables fail on load.
fn check_tabulated(cx: &mut Ctx, u: &UnsteadySpec, nr: usize, nc: usize) {
    for (i, t) in u.tabulated.iter().enumerate() {
        let p = format!("gaf.unsteady.tabulated[{i}]");
        if i > 0 && !(t.mach > u.tabulated[i - 1].mach) {
            cx.err(
                format!("{p}.mach"),
                format!(
                    "tabulated nodes must be sorted by strictly increasing Mach; {} follows {}",
                    t.mach,
                    u.tabulated[i - 1].mach
                ),
            );
        }
        if t.k.is_empty() {
            cx.err(format!("{p}.k"), "expected at least one reduced frequency");
        }
        if t.k.first().is_some_and(|k| *k < 0.0) {
            cx.err(format!("{p}.k[0]"), "reduced frequencies must be >= 0");
        }
        for j in 1..t.k.len() {
            if !(t.k[j] > t.k[j - 1]) {
                cx.err(
                    format!("{p}.k[{j}]"),
                    format!(
                        "reduced frequencies must be strictly increasing: {} does not exceed {}",
                        t.k[j],
                        t.k[j - 1]
                    ),
                );
                break;
            }
        }
        for (part, v) in [("real", &t.real), ("imag", &t.imag)] {
            if v.len() != t.k.len() {
                cx.err(
                    format!("{p}.{part}"),
                    format!(
                        "expected one matrix per reduced frequency ({}), found {}",
                        t.k.len(),
                        v.len()
                    ),
                );
                continue;
            }
            for (j, m) in v.iter().enumerate() {
                if matrix(cx, &format!("{p}.{part}[{j}]"), m, nr, nc).is_none() {
                    break;
                }
            }
        }
    }
    if let Some(r) = &u.fit.lag_roots {
        for (l, b) in r.iter().enumerate() {
            if !(*b > 0.0) {
                cx.err(
                    format!("gaf.unsteady.fit.lag_roots[{l}]"),
                    format!("lag roots must be positive, found {b}"),
                );
            }
        }
    }
}

/// One entry of `unsteady.models`, with its path.
struct Entry<'a> {
    u: &'a UnsteadySpec,
    md: &'a RfaModelSpec,
    p: &'a str,
}

/// The Roger lag block of a model (lag matrices one after the other); the lag roots must
/// agree with those of the first model. None when the model is unusable.
fn roger_block(cx: &mut Ctx, ax: &Axes, e: &Entry, lag: &mut Lag) -> Option<Vec<f64>> {
    let (u, md, p) = (e.u, e.md, e.p);
    let (nr, nc) = (ax.nr(), ax.nc());
    let (Some(roots), Some(mats)) = (&md.lag_roots, &md.lag_matrices) else {
        cx.err(p, "a Roger model needs `lag_roots` and `lag_matrices`");
        return None;
    };
    if md.r.is_some() || md.d.is_some() || md.e.is_some() {
        cx.err(p, "`r`, `d`, `e` belong to kind = \"minimum_state\"");
    }
    for (l, b) in roots.iter().enumerate() {
        if !(*b > 0.0) {
            cx.err(
                format!("{p}.lag_roots[{l}]"),
                format!("lag roots must be positive (reduced), found {b}"),
            );
        }
    }
    // A node with other roots cannot be interpolated with the first: reported, not assembled.
    let mut shared = true;
    match &*lag {
        Lag::Roger { roots: r0 } if r0 != roots => {
            cx.err(
                format!("{p}.lag_roots"),
                format!("lag roots {roots:?} differ from those of models[0] (Mach {}): {r0:?}; interpolation between flight conditions needs shared lag roots", u.models[0].mach),
            );
            shared = false;
        }
        Lag::None => {
            *lag = Lag::Roger {
                roots: roots.clone(),
            }
        }
        _ => {}
    }
    if mats.len() != roots.len() {
        cx.err(
            format!("{p}.lag_matrices"),
            format!(
                "expected one matrix per lag root ({}), found {}",
                roots.len(),
                mats.len()
            ),
        );
        return None;
    }
    let mut v = Vec::new();
    let mut complete = true;
    for (l, m) in mats.iter().enumerate() {
        let path = format!("{p}.lag_matrices[{l}]");
        match matrix(cx, &path, m, nr, nc) {
            Some(mm) => {
                ax.check_rules(cx, &path, 3, &mm, nc, true);
                v.extend(mm);
            }
            // Reported; the node cannot be assembled from a matrix of the wrong shape.
            None => complete = false,
        }
    }
    (complete && shared).then_some(v)
}

/// The minimum-state D of a model; R and E must agree with those of the first model.
fn minimum_state_block(cx: &mut Ctx, ax: &Axes, en: &Entry, lag: &mut Lag) -> Option<Vec<f64>> {
    let (u, md, p) = (en.u, en.md, en.p);
    let (nr, nc) = (ax.nr(), ax.nc());
    let (Some(r), Some(d), Some(e)) = (&md.r, &md.d, &md.e) else {
        cx.err(p, "a minimum-state model needs `r`, `d` and `e`");
        return None;
    };
    let nl = r.len();
    for (l, b) in r.iter().enumerate() {
        if !(*b < 0.0) {
            cx.err(
                format!("{p}.r[{l}]"),
                format!("the diagonal of R must be negative (stable lags), found {b}"),
            );
        }
    }
    if nl == 0 {
        cx.err(
            format!("{p}.r"),
            "expected at least one lag (the diagonal of R)",
        );
        return None;
    }
    let dm = matrix(cx, &format!("{p}.d"), d, nr, nl)?;
    if e.len() != nl {
        cx.err(
            format!("{p}.e"),
            format!(
                "expected {nl} rows (one per lag, the length of r), found {}",
                e.len()
            ),
        );
        return None;
    }
    for (l, row) in e.iter().enumerate() {
        if row.len() != nc {
            cx.err(
                format!("{p}.e[{l}]"),
                format!(
                    "expected {nc} columns (one per name in gaf.inputs), found {}",
                    row.len()
                ),
            );
            return None;
        }
    }
    let em: Vec<f64> = e.iter().flatten().copied().collect();
    match &*lag {
        Lag::MinimumState { r: r0, e: e0 } if r0 != r || *e0 != em => {
            cx.err(
                format!("{p}.r"),
                format!("R and E differ from those of models[0] (Mach {}); interpolation between flight conditions needs shared R and E", u.models[0].mach),
            );
            // Not assembled: its D need not even have the first node's number of lags.
            return None;
        }
        Lag::None => {
            *lag = Lag::MinimumState {
                r: r.clone(),
                e: em,
            }
        }
        _ => {}
    }
    // D's columns are lags, not inputs: the lag terms on the inputs are D E (rows x inputs),
    // and their RR part must vanish as a Roger lag matrix's does.
    for r in (0..nr).filter(|&r| ax.rigid_row(r)) {
        for c in (0..nc).filter(|&c| ax.rigid_col(c) || ax.control_col(c)) {
            let de: f64 = (0..nl).map(|l| dm[r * nl + l] * e[l][c]).sum();
            if de != 0.0 {
                cx.err(
                    format!("{p}.d[{r}]"),
                    format!("row `{}` of D times column `{}` of E is {de:e}: rigid-force rows x rigid/control inputs are the RR part, which belongs in the coefficient build-up (aero), not in the GAF; expected 0", ax.g.outputs[r], ax.g.inputs[c]),
                );
            }
        }
    }
    Some(dm)
}

/// The nodes of `unsteady.models` (sorted by Mach, shared lag realisation).
fn unsteady_nodes(cx: &mut Ctx, ax: &Axes, u: &UnsteadySpec, lag: &mut Lag) -> Vec<RawNode> {
    let mut raw = Vec::new();
    for (i, md) in u.models.iter().enumerate() {
        let p = format!("gaf.unsteady.models[{i}]");
        if i > 0 && !(md.mach > u.models[i - 1].mach) {
            cx.err(
                format!("{p}.mach"),
                format!(
                    "models must be sorted by strictly increasing Mach; {} follows {}",
                    md.mach,
                    u.models[i - 1].mach
                ),
            );
        }
        let Some(a) = ax.matrices(cx, &p, &md.a0, md.a1.as_ref(), md.a2.as_ref()) else {
            continue;
        };
        let entry = Entry { u, md, p: &p };
        let lag_block = match u.kind {
            RfaKind::Roger => roger_block(cx, ax, &entry, lag),
            RfaKind::MinimumState => minimum_state_block(cx, ax, &entry, lag),
        };
        let Some(lag_block) = lag_block else {
            continue;
        };
        raw.push(RawNode {
            mach: md.mach,
            a,
            lag: lag_block,
        });
    }
    raw
}

/// The row-major blocks `(data, cols)` of `rows` rows each, side by side: [B1 | B2 | ...].
fn fused_rows(rows: usize, blocks: &[(&[f64], usize)]) -> Dense {
    let cols: usize = blocks.iter().map(|b| b.1).sum();
    let mut v = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for &(b, bc) in blocks {
            v.extend_from_slice(&b[r * bc..(r + 1) * bc]);
        }
    }
    Dense::from_row_major(rows, cols, v)
}

/// The nodes with truncated rows and columns removed, [A0 | A1 | lag] fused, A2 kept where
/// any node has a non-zero one; E restricted to the kept columns.
fn assemble(ax: &Axes, raw: &[RawNode], lag: Lag) -> (Vec<GafNode>, Lag, Vec<usize>) {
    let (nr, nc) = (ax.nr(), ax.nc());
    let keep_r: Vec<usize> = (0..nr).filter(|&r| ax.rows[r].is_some()).collect();
    let keep_c: Vec<usize> = (0..nc).filter(|&c| ax.cols[c].is_some()).collect();
    let sub = |m: &[f64], ncols: usize, cols_keep: &[usize]| -> Vec<f64> {
        let mut out = Vec::with_capacity(keep_r.len() * cols_keep.len());
        for &r in &keep_r {
            for &c in cols_keep {
                out.push(m[r * ncols + c]);
            }
        }
        out
    };
    let (krn, kcn) = (keep_r.len(), keep_c.len());
    let all_lag_cols: Vec<usize> = match &lag {
        Lag::MinimumState { r, .. } => (0..r.len()).collect(),
        _ => vec![],
    };
    let has_a2 = raw.iter().any(|n| n.a[2].iter().any(|&v| v != 0.0));
    let nodes = raw
        .iter()
        .map(|n| {
            let (a0, a1) = (sub(&n.a[0], nc, &keep_c), sub(&n.a[1], nc, &keep_c));
            // The lag blocks to the right of A0 and A1: Roger A3, A4, ... (rows x cols each, so
            // that row r applies all lags in one dot product), minimum-state D (rows x n_lag).
            let lag_blocks: Vec<(Vec<f64>, usize)> = match &lag {
                Lag::None => vec![],
                Lag::Roger { roots } => (0..roots.len())
                    .map(|l| {
                        let a = &n.lag[l * nr * nc..(l + 1) * nr * nc];
                        (sub(a, nc, &keep_c), kcn)
                    })
                    .collect(),
                Lag::MinimumState { r, .. } => vec![(sub(&n.lag, r.len(), &all_lag_cols), r.len())],
            };
            let mut blocks: Vec<(&[f64], usize)> = vec![(&a0, kcn), (&a1, kcn)];
            blocks.extend(lag_blocks.iter().map(|(b, c)| (b.as_slice(), *c)));
            GafNode {
                mach: n.mach,
                fused: fused_rows(krn, &blocks),
                a2: has_a2.then(|| Dense::from_row_major(krn, kcn, sub(&n.a[2], nc, &keep_c))),
            }
        })
        .collect();
    let lag = match lag {
        Lag::MinimumState { r, e } => {
            let nl = r.len();
            let mut ek = Vec::with_capacity(nl * kcn);
            for l in 0..nl {
                for &c in &keep_c {
                    ek.push(e[l * nc + c]);
                }
            }
            Lag::MinimumState { r, e: ek }
        }
        other => other,
    };
    (nodes, lag, keep_c)
}

/// The lag states: Roger `lagL.INPUT` (one per root and kept column), minimum-state `lagL`.
fn lag_states(g: &GafSpec, lag: &Lag, keep_c: &[usize], lay: &mut Layouts) -> usize {
    let start = lay.states.len();
    match lag {
        Lag::None => {}
        Lag::Roger { roots } => {
            for l in 0..roots.len() {
                for &c in keep_c {
                    lay.state(
                        format!("lag{}.{}", l + 1, g.inputs[c]),
                        "-",
                        StateRole::Aerodynamic { group: l },
                    );
                }
            }
        }
        Lag::MinimumState { r, .. } => {
            for l in 0..r.len() {
                lay.state(
                    format!("lag{}", l + 1),
                    "-",
                    StateRole::Aerodynamic { group: l },
                );
            }
        }
    }
    start
}

/// Fits of tabulated-only GAFs, by the JSON text of the `[gaf]` section (a load, a parameter
/// change that leaves the GAF alone and a sweep over gains fit once per process).
#[allow(clippy::type_complexity)]
static FITS: std::sync::Mutex<Vec<(String, Result<(Vec<RfaModelSpec>, String), String>)>> =
    std::sync::Mutex::new(Vec::new());

/// Most fits kept by [`FITS`].
const FITS_KEPT: usize = 16;

/// The fitted models of a tabulated-only GAF (as `flexair fit-aero` writes them) and a note
/// with the fit error, or the fit's error message.
fn fit_on_load(g: &GafSpec) -> Result<(Vec<RfaModelSpec>, String), String> {
    let key = serde_json::to_string(g).unwrap_or_default();
    if let Ok(cache) = FITS.lock()
        && let Some((_, r)) = cache.iter().find(|(k, _)| *k == key)
    {
        return r.clone();
    }
    let r = crate::unsteady_fit::fit(g)
        .map(|(models, reports)| {
            let kind = g.unsteady.as_ref().map_or(RfaKind::Roger, |u| u.kind);
            let lags = models.first().map_or(0, |m| {
                m.lag_roots.as_ref().or(m.r.as_ref()).map_or(0, |r| r.len())
            });
            let errors: Vec<String> = reports
                .iter()
                .map(|r| {
                    let focus: String = r
                        .focus
                        .iter()
                        .map(|f| format!(", error {:.3e} at k = {}", f.error, f.k))
                        .collect();
                    format!(
                        "Mach {}: largest entry error {:.3e}, rms {:.3e}{focus}",
                        r.mach, r.max_rel, r.rms_rel
                    )
                })
                .collect();
            let choice = reports.first().map_or("", |r| match r.lag_choice {
                "automatic" => " chosen automatically",
                _ => "",
            });
            let note = format!(
                "gaf: only tabulated Q(ik) in the file: fitted on load ({} with {lags} lags{choice}, \
                 as `flexair fit-aero` would; {}); store the fit with `flexair fit-aero` to skip \
                 this and to review it",
                match kind {
                    RfaKind::Roger => "Roger",
                    RfaKind::MinimumState => "minimum-state",
                },
                errors.join("; ")
            );
            (models, note)
        })
        .map_err(|e| e.to_string());
    if let Ok(mut cache) = FITS.lock() {
        if cache.len() >= FITS_KEPT {
            drop(cache.remove(0));
        }
        cache.push((key, r.clone()));
    }
    r
}

pub(super) fn build(
    cx: &mut Ctx,
    g: &GafSpec,
    st: &Structure,
    surfaces: &[SurfaceSpec],
    zones: &Zones,
    lay: &mut Layouts,
    notes: &mut Vec<String>,
) -> Option<Gaf> {
    cx.positive("gaf.reference_semichord_m", g.reference_semichord_m);
    let surface_names: Vec<&str> = surfaces.iter().map(|x| x.name.as_str()).collect();
    let ax = axes(cx, g, st, &surface_names, zones);
    let (nr, nc) = (ax.nr(), ax.nc());
    if let Some(u) = &g.unsteady {
        check_tabulated(cx, u, nr, nc);
    }
    let mut lag = Lag::None;
    let raw = match (
        &g.quasi_steady,
        g.unsteady.as_ref().filter(|u| !u.models.is_empty()),
    ) {
        (Some(_), Some(_)) => {
            cx.err(
                "gaf.quasi_steady",
                "give either `quasi_steady` or `unsteady.models`, not both",
            );
            return None;
        }
        (None, None) => {
            let Some(u) = g.unsteady.as_ref().filter(|u| !u.tabulated.is_empty()) else {
                cx.err("gaf", "missing `quasi_steady` (or `unsteady.models`)");
                return None;
            };
            if cx.has_errors() {
                return None; // a broken table is reported as such, not as a failed fit
            }
            // Only tabulated data: fitted here (docs/aircraft-format.md), never ignored.
            match fit_on_load(g) {
                Ok((models, note)) => {
                    notes.push(note);
                    let fitted = UnsteadySpec {
                        models,
                        ..u.clone()
                    };
                    unsteady_nodes(cx, &ax, &fitted, &mut lag)
                }
                Err(e) => {
                    cx.err(
                        "gaf.unsteady.tabulated",
                        format!(
                            "only tabulated Q(ik) and its fit on load failed: {e} (adjust \
                             `gaf.unsteady.fit`, or give `gaf.unsteady.models`)"
                        ),
                    );
                    return None;
                }
            }
        }
        (Some(qs), None) => {
            let a = ax.matrices(
                cx,
                "gaf.quasi_steady",
                &qs.a0,
                qs.a1.as_ref(),
                qs.a2.as_ref(),
            )?;
            vec![RawNode {
                mach: 0.0,
                a,
                lag: vec![],
            }]
        }
        (None, Some(u)) => unsteady_nodes(cx, &ax, u, &mut lag),
    };
    if raw.is_empty() {
        return None;
    }
    let (nodes, lag, keep_c) = assemble(&ax, &raw, lag);
    let lag_start = lag_states(g, &lag, &keep_c, lay);
    let n_lag_states = lay.states.len() - lag_start;
    Some(Gaf::new(
        ax.rows.iter().filter_map(|r| *r).collect(),
        ax.cols.iter().filter_map(|c| *c).collect(),
        g.reference_semichord_m,
        nodes,
        lag,
        lag_start,
        n_lag_states,
        g.static_consistency,
    ))
}
