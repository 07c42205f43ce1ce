//! Generalized aerodynamic forces with named rows and columns, quasi-steady or unsteady with
//! lag states, interpolated over Mach nodes (docs/physics.md, *Generalized aerodynamic
//! forces* and *Unsteady aerodynamics (RFA lag states)*).
//!
//! Inputs xi (columns): alpha, beta, p b/V, q b/V, r b/V, surface deflections, modal
//! displacements, the zones' local gust angles alpha_g = -w_g,z / V and beta_g = -w_g,y / V
//! (`components::zones`; no rates, like the rigid-motion columns); their rates xi' (surface rates, modal rates; the rigid-motion columns take
//! none) and accelerations xi'' (surfaces). At each Mach node (weight w, linear in Mach,
//! clamped at the ends) the rows (body forces fx..fz, moments mx..mz about the CG, modal
//! generalized forces) are
//!
//! w qbar (A0 xi + (b/V) A1 xi' + lag (lag inputs)) + w qbar (b/V)^2 A2 xi''
//!
//! as one product of the fused `[A0 | A1 | lag]` with `[xi; (b/V) xi'; lag inputs]`
//! ([`GafNode::fused`]; A2 only when xi'' is non-zero). Lag states are realised without input
//! rates: Roger z_l' = -(V/b) beta_l (z_l + xi) with lag inputs z_l + xi and lag matrices
//! A_{l+2}; minimum-state z' = (V/b) R (z + E xi) with lag inputs z + E xi and D. The A2 part
//! on modal rows and columns is an added mass (rho b^2 / 2) A2 moved to the left of the modal
//! equations; on rigid rows it adds (rho b^2 / 2) A2_RF eta''.
//!
//! Static consistency (Winther/Adams): the rigid build-up already holds the static flexible
//! effect, so the rigid rows subtract A0_RF eta_s, with eta_s the quasi-static deflection
//! (K - qbar A0_FF) eta_s = qbar A0_F,rigid xi under the current rigid and control inputs.

use super::AeroIo;
use crate::dynamics::loads::{Loads, SourceLoads};
use crate::dynamics::state::EvalState;
use crate::model::var;
use crate::small_linalg::solve_in_place;
use flexair_aero::kernel::Dense;

/// A GAF row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GafRow {
    /// Body force component 0..3 (fx, fy, fz).
    Force(usize),
    /// Body moment component about the CG 0..3 (mx, my, mz).
    Moment(usize),
    /// Generalized force of kept mode k.
    Mode(usize),
}

/// A GAF column (input xi).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GafCol {
    /// Angle of attack (rad).
    Alpha,
    /// Sideslip (rad).
    Beta,
    /// p b / V.
    PNd,
    /// q b / V.
    QNd,
    /// r b / V.
    RNd,
    /// Deflection of surface i (rad).
    Surface(usize),
    /// Kept mode k (eta).
    Mode(usize),
    /// Local vertical gust angle alpha_g = -w_g,z / V of zone z (`gust_w.Z`, rad).
    GustW(usize),
    /// Local lateral gust angle beta_g = -w_g,y / V of zone z (`gust_v.Z`, rad).
    GustV(usize),
}

/// Lag realisation shared by all flight-condition nodes.
#[derive(Debug, Clone, PartialEq)]
pub enum Lag {
    /// Quasi-steady: no lag states.
    None,
    /// Roger lag roots beta_l (reduced); lag states z_l (one per column and root).
    Roger {
        /// Lag roots.
        roots: Vec<f64>,
    },
    /// Minimum-state R (diagonal, reduced) and E (n_lag x cols, row-major).
    MinimumState {
        /// Diagonal of R.
        r: Vec<f64>,
        /// E, row-major n_lag x cols.
        e: Vec<f64>,
    },
}

/// The GAF model at one flight condition.
#[derive(Debug, Clone, PartialEq)]
pub struct GafNode {
    /// Mach number of the node.
    pub mach: f64,
    /// [A0 | A1 | lag] side by side, rows x (2 cols + lag columns): the unsteady product
    /// A0 xi + (b/V) A1 xi' + lag (lag inputs) as one matrix-vector product. The lag part is
    /// Roger [A3 | A4 | ...] (rows x (lags x cols), lag l over columns 2 cols + l cols ..) or
    /// minimum-state D (rows x n_lag). A0 alone is its leading `cols` columns.
    pub fused: Dense,
    /// A2 (rows x cols), when any node has a non-zero A2.
    pub a2: Option<Dense>,
}

/// Generalized aerodynamic forces with named rows and columns (truncated modes removed),
/// quasi-steady (one node, no lags) or unsteady (lag states, nodes over Mach).
#[derive(Debug, Clone, PartialEq)]
pub struct Gaf {
    /// Row meanings.
    pub rows: Vec<GafRow>,
    /// Column meanings.
    pub cols: Vec<GafCol>,
    /// Reference semichord b (m).
    pub semichord: f64,
    /// Nodes sorted by Mach (at least one).
    pub nodes: Vec<GafNode>,
    /// Lag realisation.
    pub lag: Lag,
    /// Index of the first lag state.
    pub lag_start: usize,
    /// Number of lag states.
    pub n_lag_states: usize,
    /// Static aeroelastic consistency (subtract A0_RF eta_static).
    pub static_consistency: bool,
    /// The columns as runs by source ([`Gaf::inputs`]).
    col_runs: Vec<ColRun>,
    /// The rows as runs by target ([`Gaf::distribute`]).
    row_runs: Vec<RowRun>,
}

/// Consecutive columns with one source: a rigid-motion input, or surfaces (modes) whose
/// indices follow each other, gathered as one slice.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ColRun {
    Rigid {
        col: usize,
        kind: GafCol,
    },
    Surfaces {
        col: usize,
        first: usize,
        len: usize,
    },
    Modes {
        col: usize,
        first: usize,
        len: usize,
    },
}

/// Consecutive rows with one target: a body force or moment component, or modal rows whose
/// modes follow each other.
#[derive(Debug, Clone, Copy, PartialEq)]
enum RowRun {
    Force {
        row: usize,
        i: usize,
    },
    Moment {
        row: usize,
        i: usize,
    },
    Modes {
        row: usize,
        first: usize,
        len: usize,
    },
}

fn col_runs(cols: &[GafCol]) -> Vec<ColRun> {
    let mut runs: Vec<ColRun> = Vec::new();
    for (c, col) in cols.iter().enumerate() {
        let extended = match (runs.last_mut(), *col) {
            (Some(ColRun::Surfaces { first, len, .. }), GafCol::Surface(i))
                if i == *first + *len =>
            {
                *len += 1;
                true
            }
            (Some(ColRun::Modes { first, len, .. }), GafCol::Mode(k)) if k == *first + *len => {
                *len += 1;
                true
            }
            _ => false,
        };
        if !extended {
            runs.push(match *col {
                GafCol::Surface(i) => ColRun::Surfaces {
                    col: c,
                    first: i,
                    len: 1,
                },
                GafCol::Mode(k) => ColRun::Modes {
                    col: c,
                    first: k,
                    len: 1,
                },
                kind => ColRun::Rigid { col: c, kind },
            });
        }
    }
    runs
}

fn row_runs(rows: &[GafRow]) -> Vec<RowRun> {
    let mut runs: Vec<RowRun> = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        if let (Some(RowRun::Modes { first, len, .. }), GafRow::Mode(k)) = (runs.last_mut(), *row)
            && k == *first + *len
        {
            *len += 1;
            continue;
        }
        runs.push(match *row {
            GafRow::Force(i) => RowRun::Force { row: r, i },
            GafRow::Moment(i) => RowRun::Moment { row: r, i },
            GafRow::Mode(k) => RowRun::Modes {
                row: r,
                first: k,
                len: 1,
            },
        });
    }
    runs
}

/// Node weights of one flight condition: ((i, w_i), (j, w_j)).
pub type Weights = [(usize, f64); 2];

impl Gaf {
    /// A GAF of `rows` x `cols` over `nodes` with the lag realisation `lag`, whose lag states
    /// start at `lag_start`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        rows: Vec<GafRow>,
        cols: Vec<GafCol>,
        semichord: f64,
        nodes: Vec<GafNode>,
        lag: Lag,
        lag_start: usize,
        n_lag_states: usize,
        static_consistency: bool,
    ) -> Self {
        Self {
            col_runs: col_runs(&cols),
            row_runs: row_runs(&rows),
            rows,
            cols,
            semichord,
            nodes,
            lag,
            lag_start,
            n_lag_states,
            static_consistency,
        }
    }

    /// Interpolation nodes and weights at `mach` (linear in Mach between nodes, clamped to the
    /// end nodes outside the grid). Returns ((i, wi), (j, wj)) and whether `mach` was outside.
    #[inline]
    pub fn weights(&self, mach: f64) -> (Weights, bool) {
        let n = self.nodes.len();
        if n == 1 {
            return ([(0, 1.0), (0, 0.0)], false);
        }
        if mach <= self.nodes[0].mach {
            return ([(0, 1.0), (0, 0.0)], mach < self.nodes[0].mach);
        }
        if mach >= self.nodes[n - 1].mach {
            return ([(n - 1, 1.0), (n - 1, 0.0)], mach > self.nodes[n - 1].mach);
        }
        let j = self.nodes.partition_point(|x| x.mach <= mach).min(n - 1);
        let i = j - 1;
        let w = (mach - self.nodes[i].mach) / (self.nodes[j].mach - self.nodes[i].mach);
        ([(i, 1.0 - w), (j, w)], false)
    }

    /// Entry (r, c) of A_k (k = 0, 1, 2) of node `node`.
    #[inline]
    pub fn node_entry(&self, node: usize, k: usize, r: usize, c: usize) -> f64 {
        let nd = &self.nodes[node];
        match k {
            0 => nd.fused.get(r, c),
            1 => nd.fused.get(r, self.cols.len() + c),
            _ => nd.a2.as_ref().map_or(0.0, |a| a.get(r, c)),
        }
    }

    /// Entry (r, c) of A_k interpolated with `w`.
    #[inline]
    pub fn entry(&self, k: usize, r: usize, c: usize, w: &Weights) -> f64 {
        w.iter()
            .filter(|(_, wi)| *wi != 0.0)
            .map(|&(i, wi)| wi * self.node_entry(i, k, r, c))
            .sum()
    }

    /// Whether any node has a non-zero A2 entry on modal rows and columns (added mass).
    pub fn has_apparent_mass(&self) -> bool {
        (0..self.nodes.len()).any(|nd| {
            self.rows.iter().enumerate().any(|(r, row)| {
                matches!(row, GafRow::Mode(_))
                    && self.cols.iter().enumerate().any(|(c, col)| {
                        matches!(col, GafCol::Mode(_)) && self.node_entry(nd, 2, r, c) != 0.0
                    })
            })
        })
    }

    /// Lag-root group of every lag state (Roger: the root; minimum-state: the lag itself).
    pub fn lag_groups(&self) -> Vec<usize> {
        let nc = self.cols.len();
        match &self.lag {
            Lag::None => vec![],
            Lag::Roger { roots } => (0..roots.len())
                .flat_map(|l| std::iter::repeat_n(l, nc))
                .collect(),
            Lag::MinimumState { r, .. } => (0..r.len()).collect(),
        }
    }
}

/// Scratch space of the GAF products.
#[derive(Debug, Clone)]
pub struct GafWork {
    xi_ddot: Vec<f64>,
    out: Vec<f64>,
    /// Input of the fused product: [xi, (b/V) xi', lag inputs]; its first part is xi.
    fused_in: Vec<f64>,
    /// Node weights of the evaluation.
    pub w: Weights,
    eta_s: Vec<f64>,
    static_mat: Vec<f64>,
    has_a2: bool,
}

impl GafWork {
    /// For `g` over `modes` kept modes.
    pub fn new(g: &Gaf, modes: usize) -> Self {
        let (nr, nc) = (g.rows.len(), g.cols.len());
        Self {
            xi_ddot: vec![0.0; nc],
            out: vec![0.0; nr],
            fused_in: vec![0.0; 2 * nc + g.n_lag_states],
            w: [(0, 1.0), (0, 0.0)],
            eta_s: vec![0.0; modes],
            static_mat: vec![0.0; modes * modes],
            has_a2: g.nodes.iter().any(|n| n.a2.is_some()),
        }
    }
}

impl Gaf {
    /// The inputs xi (the first part of the fused input) of the last fill.
    #[inline]
    fn xi<'a>(&self, w: &'a GafWork) -> &'a [f64] {
        &w.fused_in[..self.cols.len()]
    }

    /// Fill xi, (b/V) xi' (the first two parts of the fused input) and, with an A2, xi'' from
    /// the evaluation state, a run of columns at a time; with `quasi_static` the rates are
    /// zero. Returns the b/V of the A1 input (0 quasi-static).
    #[inline(always)]
    fn inputs(&self, st: &EvalState, w: &mut GafWork, quasi_static: bool) -> f64 {
        let nc = self.cols.len();
        let airspeed = st.air.airspeed;
        let bv = if airspeed > 0.0 && !quasi_static {
            self.semichord / airspeed
        } else {
            0.0
        };
        let omega = &st.rigid.omega_b;
        let inv_v = if airspeed > 1e-6 { 1.0 / airspeed } else { 0.0 };
        let (xs, rest) = w.fused_in.split_at_mut(nc);
        let xds = &mut rest[..nc];
        let dd = w.has_a2.then_some(&mut w.xi_ddot);
        for run in &self.col_runs {
            match *run {
                ColRun::Rigid { col, kind } => {
                    xs[col] = match kind {
                        GafCol::Alpha => st.vars[var::ALPHA],
                        GafCol::Beta => st.vars[var::BETA],
                        GafCol::GustW(z) | GafCol::GustV(z) => {
                            let w = &st.zone_gust_b[z];
                            let c = if matches!(kind, GafCol::GustW(_)) {
                                w.z
                            } else {
                                w.y
                            };
                            -c * inv_v
                        }
                        _ => {
                            let rate = match kind {
                                GafCol::PNd => omega.x,
                                GafCol::QNd => omega.y,
                                _ => omega.z,
                            };
                            if airspeed > 1e-6 {
                                rate * self.semichord / airspeed
                            } else {
                                0.0
                            }
                        }
                    };
                    xds[col] = bv * 0.0;
                }
                // Element by element, both inputs in one loop: a block copy of values just
                // written by scalar stores (or read right after as vectors by the product)
                // stalls on store forwarding.
                ColRun::Surfaces { col, first, len } => scaled_pair(
                    (&mut xs[col..col + len], &mut xds[col..col + len]),
                    (
                        &st.defl[first..first + len],
                        &st.defl_dot[first..first + len],
                    ),
                    bv,
                ),
                ColRun::Modes { col, first, len } => scaled_pair(
                    (&mut xs[col..col + len], &mut xds[col..col + len]),
                    (&st.eta[first..first + len], &st.eta_dot[first..first + len]),
                    bv,
                ),
            }
        }
        if let Some(dd) = dd {
            for run in &self.col_runs {
                match *run {
                    ColRun::Surfaces { col, first, len } if !quasi_static => {
                        dd[col..col + len].copy_from_slice(&st.defl_ddot[first..first + len]);
                    }
                    ColRun::Rigid { col, .. } => dd[col] = 0.0,
                    ColRun::Surfaces { col, len, .. } | ColRun::Modes { col, len, .. } => {
                        dd[col..col + len].fill(0.0);
                    }
                }
            }
        }
        bv
    }

    /// Rows of the product into the aerodynamic loads and the generalized forces, a run of
    /// rows at a time.
    #[inline(always)]
    fn distribute(&self, out: &[f64], loads: &mut Loads) {
        let rigid = &mut loads.sources[Loads::AERO];
        for run in &self.row_runs {
            match *run {
                RowRun::Force { row, i } => rigid.force[i] += out[row],
                RowRun::Moment { row, i } => rigid.moment[i] += out[row],
                RowRun::Modes { row, first, len } => {
                    for (q, o) in loads.q[first..first + len]
                        .iter_mut()
                        .zip(&out[row..row + len])
                    {
                        *q += o;
                    }
                }
            }
        }
    }

    /// Quasi-static rows qbar A0 xi (no rates, no lags).
    pub fn quasi_static(&self, st: &EvalState, w: &mut GafWork, loads: &mut Loads) {
        self.inputs(st, w, true);
        let qbar = st.air.qbar;
        let nc = self.cols.len();
        w.out.fill(0.0);
        for &(ni, wi) in &w.w {
            if wi != 0.0 {
                self.nodes[ni]
                    .fused
                    .gemv_leading(nc, &w.fused_in, wi * qbar, true, &mut w.out);
            }
        }
        self.distribute(&w.out, loads);
    }

    /// `f(a, b, r, c)` for every entry (r, c) with a modal row and a modal column whose modes
    /// are `modes[a]` and `modes[b]`.
    fn modal_block(&self, modes: &[usize], mut f: impl FnMut(usize, usize, usize, usize)) {
        for (r, row) in self.rows.iter().enumerate() {
            let GafRow::Mode(kr) = *row else { continue };
            let Some(a) = modes.iter().position(|&k| k == kr) else {
                continue;
            };
            for (c, col) in self.cols.iter().enumerate() {
                let GafCol::Mode(kc) = *col else { continue };
                if let Some(b) = modes.iter().position(|&k| k == kc) {
                    f(a, b, r, c);
                }
            }
        }
    }

    /// Subtract qbar A0 on the modal rows and columns `modes` from `jac`.
    pub fn subtract_stiffness(
        &self,
        st: &EvalState,
        w: &GafWork,
        modes: &[usize],
        jac: &mut [f64],
    ) {
        let n = modes.len();
        let qbar = st.air.qbar;
        self.modal_block(modes, |a, b, r, c| {
            jac[a * n + b] -= qbar * self.entry(0, r, c, &w.w);
        });
    }

    /// Quasi-static deflection eta_s of all kept modes under the current rigid and control
    /// inputs (module docs), from the xi of the last quasi-static fill.
    fn static_deflection(&self, stiffness: &[f64], qbar: f64, w: &mut GafWork) {
        let nk = w.eta_s.len();
        w.static_mat.copy_from_slice(&stiffness[..nk * nk]);
        w.eta_s.fill(0.0);
        for (r, row) in self.rows.iter().enumerate() {
            let GafRow::Mode(kr) = *row else { continue };
            for (c, col) in self.cols.iter().enumerate() {
                let a = qbar * self.entry(0, r, c, &w.w);
                match *col {
                    GafCol::Mode(kc) => w.static_mat[kr * nk + kc] -= a,
                    _ => w.eta_s[kr] += a * w.fused_in[c],
                }
            }
        }
        solve_in_place(&mut w.static_mat, nk, &mut w.eta_s);
    }

    /// The lag inputs into the fused input: Roger z_l + xi (lag l, all columns),
    /// minimum-state z + E xi.
    #[inline]
    fn lag_inputs(&self, w: &mut GafWork, lag_x: &[f64]) {
        let nc = self.cols.len();
        let (head, lag_in) = w.fused_in.split_at_mut(2 * nc);
        let xi = &head[..nc];
        match &self.lag {
            Lag::None => {}
            // No columns left (all truncated): Roger has no lag states then.
            Lag::Roger { .. } if nc == 0 => {}
            Lag::Roger { roots } => {
                for l in 0..roots.len() {
                    let (o, z) = (
                        &mut lag_in[l * nc..(l + 1) * nc],
                        &lag_x[l * nc..(l + 1) * nc],
                    );
                    for c in 0..nc {
                        o[c] = z[c] + xi[c];
                    }
                }
            }
            Lag::MinimumState { .. } if nc == 0 => lag_in.copy_from_slice(lag_x),
            Lag::MinimumState { e, .. } => {
                for ((o, z), er) in lag_in.iter_mut().zip(lag_x).zip(e.chunks_exact(nc)) {
                    *o = z + er.iter().zip(xi).map(|(a, b)| a * b).sum::<f64>();
                }
            }
        }
    }

    /// Lag-state derivatives from the lag inputs (Roger z_l' = -(V/b) beta_l (z_l + xi),
    /// minimum-state z' = (V/b) R (z + E xi); both equal the classical x' = (V/b)(...) x + xi'
    /// forms for constant V).
    #[inline]
    fn lag_derivatives(&self, vt: f64, w: &GafWork, d: &mut [f64]) {
        let nc = self.cols.len();
        let vb = vt / self.semichord;
        let lag_in = &w.fused_in[2 * nc..];
        match &self.lag {
            Lag::None => {}
            Lag::Roger { .. } if nc == 0 => {}
            Lag::Roger { roots } => {
                for (l, beta) in roots.iter().enumerate() {
                    // (-vb * beta) * v, the association of the per-element form.
                    let f = -vb * beta;
                    let (o, v) = (&mut d[l * nc..(l + 1) * nc], &lag_in[l * nc..(l + 1) * nc]);
                    for c in 0..nc {
                        o[c] = f * v[c];
                    }
                }
            }
            Lag::MinimumState { r, .. } => {
                for ((o, v), rl) in d.iter_mut().zip(lag_in).zip(r) {
                    *o = vb * rl * v;
                }
            }
        }
    }

    /// The unsteady rows with rates and the lag states `io.x` (module docs) into the loads,
    /// and the lag derivatives into `io.dx`; `stiffness` is the generalized stiffness K over the kept modes (row-major).
    #[inline(always)]
    pub fn elastic(&self, stiffness: &[f64], st: &EvalState, w: &mut GafWork, io: AeroIo) {
        let qbar = st.air.qbar;
        if self.static_consistency {
            // xi of the rigid and control columns, quasi-static, for the static deflection.
            self.inputs(st, w, true);
            self.static_deflection(stiffness, qbar, w);
        }
        let bv = self.inputs(st, w, false);
        w.out.fill(0.0);
        // One product [A0 | A1 | lag] [xi; (b/V) xi'; lag inputs] per node.
        self.lag_inputs(w, io.x);
        let use_a2 = w.has_a2 && bv != 0.0 && w.xi_ddot.iter().any(|v| *v != 0.0);
        for &(ni, wi) in &w.w {
            if wi == 0.0 {
                continue;
            }
            let nd = &self.nodes[ni];
            nd.fused.gemv(&w.fused_in, wi * qbar, true, &mut w.out);
            if use_a2 && let Some(a2) = &nd.a2 {
                a2.gemv(&w.xi_ddot, wi * qbar * bv * bv, true, &mut w.out);
            }
        }
        if self.static_consistency {
            // Subtract the static part of RF: A0_RF eta_s.
            for (r, row) in self.rows.iter().enumerate() {
                if !matches!(row, GafRow::Force(_) | GafRow::Moment(_)) {
                    continue;
                }
                for (c, col) in self.cols.iter().enumerate() {
                    if let GafCol::Mode(k) = *col {
                        w.out[r] -= qbar * self.entry(0, r, c, &w.w) * w.eta_s[k];
                    }
                }
            }
        }
        self.distribute(&w.out, io.loads);
        self.lag_derivatives(st.air.airspeed, w, io.dx);
    }

    /// The added mass rho b^2 / 2 on the modal equations.
    #[inline]
    fn added(&self, st: &EvalState) -> f64 {
        0.5 * st.air.density * self.semichord * self.semichord
    }

    /// Subtract (rho b^2 / 2) A2 on the dynamic modes `modes` from `mass`.
    pub fn added_mass(&self, st: &EvalState, w: &GafWork, modes: &[usize], mass: &mut [f64]) {
        let n = modes.len();
        let added = self.added(st);
        self.modal_block(modes, |a, b, r, c| {
            mass[a * n + b] -= added * self.entry(2, r, c, &w.w);
        });
    }

    /// The rigid rows' added-mass loads (rho b^2 / 2) A2_RF eta''.
    pub fn added_mass_loads(&self, st: &EvalState, w: &GafWork, rigid: &mut SourceLoads) {
        let added = self.added(st);
        for (r, row) in self.rows.iter().enumerate() {
            let (GafRow::Force(i) | GafRow::Moment(i)) = *row else {
                continue;
            };
            let mut s = 0.0;
            for (c, col) in self.cols.iter().enumerate() {
                if let GafCol::Mode(kc) = *col {
                    s += self.entry(2, r, c, &w.w) * st.eta_ddot[kc];
                }
            }
            if matches!(row, GafRow::Force(_)) {
                rigid.force[i] += added * s;
            } else {
                rigid.moment[i] += added * s;
            }
        }
    }

    /// Lag states at their equilibrium for the inputs xi of the last evaluation (x_l = 0):
    /// Roger z_l = -xi, minimum-state z = -E xi.
    pub fn lag_equilibrium(&self, w: &GafWork, lag_x: &mut [f64]) {
        let nc = self.cols.len();
        match &self.lag {
            Lag::None => {}
            Lag::Roger { roots } => {
                for l in 0..roots.len() {
                    for c in 0..nc {
                        lag_x[l * nc + c] = -self.xi(w)[c];
                    }
                }
            }
            Lag::MinimumState { r, e } => {
                for l in 0..r.len() {
                    let er = &e[l * nc..(l + 1) * nc];
                    lag_x[l] = -er.iter().zip(self.xi(w)).map(|(a, b)| a * b).sum::<f64>();
                }
            }
        }
    }
}

/// x = a and xd = f b, element by element in one loop (see [`Gaf::inputs`]).
#[inline(always)]
fn scaled_pair(out: (&mut [f64], &mut [f64]), src: (&[f64], &[f64]), f: f64) {
    out.0.copy_from_slice(src.0);
    for (xd, b) in out.1.iter_mut().zip(src.1) {
        *xd = f * b;
    }
}
