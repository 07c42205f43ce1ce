//! p-k flutter analysis on the tabulated Q(ik) of `gaf.unsteady.tabulated` (no RFA), as a
//! cross-check of the state-space sweep.
//!
//! Clamped, modal: for the dynamic (kept) modes, M = diag(M_j), C = diag(2 zeta_j w_j M_j),
//! K = diag(w_j^2 M_j) (the full generalized M, C, K of `[structure]` when the file gives
//! them), and Q the modal rows and columns of the tabulated GAF (a mode missing
//! from the table has a zero row/column), so that
//! [ (V/b)^2 M p_bar^2 + (V/b) C p_bar + K - qbar Q(ik) ] xi = 0 is solved by
//! [`flexair_aero::pk_method`] (iteration on k until Im p_bar = k).
//!
//! - **Interpolation in k**: a natural cubic spline through the tabulated points, separately
//!   for the real and imaginary part of every entry; above the largest tabulated k the spline
//!   is continued linearly with its end slope (the number of such evaluations is reported as a
//!   warning), below the smallest (if > 0) likewise.
//! - **Interpolation in Mach**: linear between the tabulated Mach nodes, clamped to the end
//!   nodes (as the model's GAF nodes), at the Mach number of each speed at the altitude.
//! - **Continuation**: with one Mach node (Q independent of the speed),
//!   [`flexair_aero::pk_method::pk_sweep`] continues every mode from the previous speed. With
//!   several nodes Q changes with the speed, so every speed is solved by
//!   [`flexair_aero::pk_method::pk_solve`] (modes started at their in-vacuo frequencies) and
//!   roots are assigned to the previous speed's by the Hungarian method on |dp| / |p|.
//! - **Onset**: as the state-space sweep: first interval where a mode's Re p turns positive,
//!   bisected to the relative tolerance (each midpoint solved by the same continuation from the
//!   start of the sweep), Re p interpolated linearly in the final bracket. Divergence is static:
//!   the first sign change of det(K - qbar Re Q(0)), bisected in speed.

use super::track;
use super::{
    FlutterOptions, FlutterResult, Instability, InstabilityKind, SweepParameter, SweepPoint,
    TrackedMode, growing,
};
use crate::LoadedAircraft;
use crate::error::Error;
use crate::model::ModeRole;
use crate::unsteady_fit::tabulated;
use faer::{Mat, c64};
use flexair_aero::complex::CMat;
use flexair_aero::pk_method::{PkOptions, PkRoot, StructuralModel, pk_solve, pk_sweep};
use flexair_aero::spline::{eval as spline_eval, natural_second as spline_second};
use std::cell::Cell;

/// Natural cubic spline data of one Mach node (entries of the modal Q).
#[derive(Debug, Clone)]
struct Node {
    mach: f64,
    k: Vec<f64>,
    /// values[e][i]: real parts of entry e at k[i]; then imaginary parts (entries n*n..2n*n).
    values: Vec<Vec<f64>>,
    /// Second derivatives, same layout.
    second: Vec<Vec<f64>>,
}

impl Node {
    fn eval(&self, n: usize, x: f64) -> CMat {
        let nn = n * n;
        Mat::from_fn(n, n, |r, c| {
            let e = r * n + c;
            c64::new(
                spline_eval(&self.k, &self.values[e], &self.second[e], x),
                spline_eval(&self.k, &self.values[nn + e], &self.second[nn + e], x),
            )
        })
    }
}

/// The modal tabulated GAF with its interpolation.
#[derive(Debug)]
pub struct ModalQ {
    n: usize,
    nodes: Vec<Node>,
    k_range: (f64, f64),
    outside: Cell<usize>,
    /// Names of the modes (rows and columns), file order.
    pub modes: Vec<String>,
}

impl ModalQ {
    /// From the aircraft's `gaf.unsteady.tabulated` (dynamic modes only).
    pub fn new(a: &LoadedAircraft) -> Result<Self, Error> {
        let gaf = a.source.spec.gaf.as_ref().ok_or_else(|| {
            Error::invalid(
                "gaf",
                "p-k needs tabulated Q(ik): the aircraft has no [gaf]",
            )
        })?;
        let tab = gaf
            .unsteady
            .as_ref()
            .map(|u| u.tabulated.as_slice())
            .unwrap_or(&[]);
        if tab.is_empty() {
            return Err(Error::invalid(
                "gaf.unsteady.tabulated",
                "p-k needs tabulated Q(ik) (gaf.unsteady.tabulated); the file has none",
            ));
        }
        let modes: Vec<String> = a
            .model
            .structure
            .modes
            .iter()
            .filter(|m| matches!(m.role, ModeRole::Dynamic { .. }))
            .map(|m| m.name.clone())
            .collect();
        if modes.is_empty() {
            return Err(Error::invalid(
                "modes",
                "p-k needs at least one dynamic mode",
            ));
        }
        let n = modes.len();
        let rows: Vec<Option<usize>> = modes
            .iter()
            .map(|m| gaf.outputs.iter().position(|o| o == m))
            .collect();
        let cols: Vec<Option<usize>> = modes
            .iter()
            .map(|m| gaf.inputs.iter().position(|o| o == m))
            .collect();
        let mut nodes = Vec::new();
        let mut k_range = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, t) in tab.iter().enumerate() {
            let path = format!("gaf.unsteady.tabulated[{i}]");
            let d = tabulated(t, &path)?;
            if d.n_out() != gaf.outputs.len() || d.n_in() != gaf.inputs.len() {
                return Err(Error::invalid(
                    path,
                    format!(
                        "matrices are {} x {}, expected {} x {} (gaf.outputs x gaf.inputs)",
                        d.n_out(),
                        d.n_in(),
                        gaf.outputs.len(),
                        gaf.inputs.len()
                    ),
                ));
            }
            if i > 0 && !(t.mach > tab[i - 1].mach) {
                return Err(Error::invalid(
                    format!("{path}.mach"),
                    "tabulated nodes must be sorted by strictly increasing Mach",
                ));
            }
            let mut values = vec![Vec::with_capacity(d.len()); 2 * n * n];
            for q in &d.q {
                for r in 0..n {
                    for c in 0..n {
                        let v = match (rows[r], cols[c]) {
                            (Some(i), Some(j)) => q[(i, j)],
                            _ => c64::new(0.0, 0.0),
                        };
                        values[r * n + c].push(v.re);
                        values[n * n + r * n + c].push(v.im);
                    }
                }
            }
            let second = values.iter().map(|y| spline_second(&d.k, y)).collect();
            k_range.0 = k_range.0.min(d.k[0]);
            k_range.1 = k_range.1.max(d.k[d.len() - 1]);
            nodes.push(Node {
                mach: t.mach,
                k: d.k.clone(),
                values,
                second,
            });
        }
        Ok(Self {
            n,
            nodes,
            k_range,
            outside: Cell::new(0),
            modes,
        })
    }

    /// Number of Mach nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Interpolated modal Q(ik) at `mach`.
    pub fn eval(&self, k: f64, mach: f64) -> CMat {
        if k > self.k_range.1 * (1.0 + 1e-12) || k < self.k_range.0 * (1.0 - 1e-12) {
            self.outside.set(self.outside.get() + 1);
        }
        let nd = &self.nodes;
        let last = nd.len() - 1;
        if nd.len() == 1 || mach <= nd[0].mach {
            return nd[0].eval(self.n, k);
        }
        if mach >= nd[last].mach {
            return nd[last].eval(self.n, k);
        }
        let j = nd.partition_point(|x| x.mach <= mach).clamp(1, last);
        let i = j - 1;
        let w = (mach - nd[i].mach) / (nd[j].mach - nd[i].mach);
        let a = nd[i].eval(self.n, k);
        let b = nd[j].eval(self.n, k);
        Mat::from_fn(self.n, self.n, |r, c| a[(r, c)] * (1.0 - w) + b[(r, c)] * w)
    }

    /// Evaluations outside the tabulated k range so far.
    pub fn outside_evaluations(&self) -> usize {
        self.outside.get()
    }
}

fn aero_err(e: flexair_aero::AeroError) -> Error {
    Error::invalid("p-k", e.to_string())
}

/// The clamped modal structure of the dynamic modes (module docs), with mode names.
pub fn structure(a: &LoadedAircraft) -> Result<(StructuralModel, Vec<String>), Error> {
    let modes: Vec<_> = a
        .model
        .structure
        .modes
        .iter()
        .filter(|m| matches!(m.role, ModeRole::Dynamic { .. }))
        .collect();
    let n = modes.len();
    let st = &a.model.structure;
    // Kept indices of the dynamic modes (all kept modes with full matrices).
    let kept = &st.dynamic;
    let (m, c, k) = if st.matrices.is_some() {
        (
            Mat::from_fn(n, n, |i, j| st.mass_ij(kept[i], kept[j])),
            Mat::from_fn(n, n, |i, j| st.damping_ij(kept[i], kept[j])),
            Mat::from_fn(n, n, |i, j| st.stiffness_ij(kept[i], kept[j])),
        )
    } else {
        let diag =
            |f: &dyn Fn(usize) -> f64| Mat::from_fn(n, n, |i, j| if i == j { f(i) } else { 0.0 });
        (
            diag(&|i| modes[i].mass),
            diag(&|i| 2.0 * modes[i].zeta * modes[i].omega * modes[i].mass),
            diag(&|i| modes[i].omega * modes[i].omega * modes[i].mass),
        )
    };
    let s = StructuralModel::new(m, Some(c), k).map_err(aero_err)?;
    Ok((s, modes.iter().map(|m| m.name.clone()).collect()))
}

struct PkProblem {
    structure: StructuralModel,
    q: ModalQ,
    rho: f64,
    a_sound: f64,
    b: f64,
    options: PkOptions,
    /// Mode names in the order of the in-vacuo frequencies (p-k mode index j).
    names: Vec<String>,
}

impl PkProblem {
    /// Roots at every speed of `speeds` with continuation (module docs): roots[s][j].
    fn track(&self, speeds: &[f64]) -> Result<Vec<Vec<PkRoot>>, Error> {
        if self.q.n_nodes() == 1 {
            let mach = speeds[0] / self.a_sound;
            let sw = pk_sweep(
                &self.structure,
                |k| self.q.eval(k, mach),
                self.rho,
                self.b,
                speeds,
                &self.options,
            )
            .map_err(aero_err)?;
            return Ok(sw.roots);
        }
        let mut out: Vec<Vec<PkRoot>> = Vec::with_capacity(speeds.len());
        for &v in speeds {
            let mach = v / self.a_sound;
            let roots = pk_solve(
                &self.structure,
                |k| self.q.eval(k, mach),
                self.rho,
                self.b,
                v,
                &self.options,
            )
            .map_err(aero_err)?;
            match out.last() {
                None => out.push(roots),
                Some(prev) => {
                    let m = roots.len();
                    let mut c = vec![0.0; m * m];
                    for (i, a) in prev.iter().enumerate() {
                        for (j, b) in roots.iter().enumerate() {
                            c[i * m + j] =
                                (a.p - b.p).norm() / a.p.norm().max(b.p.norm()).max(1e-9);
                        }
                    }
                    let h = track::hungarian(&c, m);
                    out.push(h.iter().map(|&j| roots[j]).collect());
                }
            }
        }
        Ok(out)
    }

    fn det_static(&self, v: f64) -> f64 {
        let q0 = self.q.eval(0.0, v / self.a_sound);
        let qd = 0.5 * self.rho * v * v;
        let n = self.structure.n_dof();
        let a = Mat::from_fn(n, n, |i, j| {
            self.structure.stiffness[(i, j)] - qd * q0[(i, j)].re
        });
        a.determinant()
    }
}

/// p-k sweep over true airspeeds `speeds` (clamped; `opts.clamped` is ignored).
pub fn sweep(
    aircraft: &LoadedAircraft,
    speeds: &[f64],
    opts: &FlutterOptions,
) -> Result<FlutterResult, Error> {
    opts.validate()?;
    if speeds.is_empty() {
        return Err(Error::invalid("sweep", "no sweep values"));
    }
    for (i, &v) in speeds.iter().enumerate() {
        if !(v.is_finite() && v > 0.0) || (i > 0 && !(v > speeds[i - 1])) {
            return Err(Error::invalid(
                "sweep",
                format!(
                    "airspeeds must be positive, finite and strictly increasing (value {i}: {v})"
                ),
            ));
        }
    }
    let (structure, file_names) = structure(aircraft)?;
    let q = ModalQ::new(aircraft)?;
    // The semichord of the table (the model's GAF may be a fit of it, or absent).
    let semichord = aircraft
        .source
        .spec
        .gaf
        .as_ref()
        .map(|g| g.reference_semichord_m)
        .ok_or_else(|| Error::invalid("gaf", "p-k needs tabulated Q(ik) and a [gaf] section"))?;
    let air = opts.environment.atmosphere.at_geometric(opts.altitude);
    // p-k mode j is the j-th in-vacuo frequency (ascending).
    let mut order: Vec<usize> = (0..file_names.len()).collect();
    order.sort_by(|&i, &j| {
        { structure.stiffness[(i, i)] / structure.mass[(i, i)] }
            .total_cmp(&(structure.stiffness[(j, j)] / structure.mass[(j, j)]))
    });
    let names: Vec<String> = order
        .iter()
        .map(|&i| format!("elastic: {}", file_names[i]))
        .collect();
    let pb = PkProblem {
        structure,
        q,
        rho: air.density,
        a_sound: air.speed_of_sound,
        b: semichord,
        options: PkOptions {
            speed_tol: opts.tolerance,
            ..PkOptions::default()
        },
        names,
    };
    let roots = pb.track(speeds)?;
    let point = |v: f64| SweepPoint {
        parameter: v,
        airspeed: v,
        mach: v / air.speed_of_sound,
        qbar: 0.5 * air.density * v * v,
    };
    let nm = pb.names.len();
    let val = |r: &PkRoot| (r.p.re, r.p.im);
    let mut warnings = Vec::new();
    let mut instabilities = Vec::new();
    let mut unstable_at_start = Vec::new();
    for j in 0..nm {
        if growing(val(&roots[0][j])) {
            unstable_at_start.push(pb.names[j].clone());
            continue;
        }
        let Some(s) = (1..speeds.len())
            .find(|&s| growing(val(&roots[s][j])) && !growing(val(&roots[s - 1][j])))
        else {
            continue;
        };
        let (mut lo, mut hi) = ((speeds[s - 1], roots[s - 1][j]), (speeds[s], roots[s][j]));
        let mut steps = 0;
        while hi.0 - lo.0 > opts.tolerance * hi.0 && steps < 60 {
            let mid = 0.5 * (lo.0 + hi.0);
            let mut sp: Vec<f64> = speeds[..s].to_vec();
            sp.push(mid);
            let r = pb.track(&sp)?;
            let rm = r[r.len() - 1][j];
            if growing(val(&rm)) {
                hi = (mid, rm);
            } else {
                lo = (mid, rm);
            }
            steps += 1;
        }
        let t = if hi.1.p.re != lo.1.p.re {
            (-lo.1.p.re / (hi.1.p.re - lo.1.p.re)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let v = lo.0 + t * (hi.0 - lo.0);
        let im = lo.1.p.im + t * (hi.1.p.im - lo.1.p.im);
        let sp = point(v);
        instabilities.push(Instability {
            kind: InstabilityKind::Flutter,
            mode: pb.names[j].clone(),
            track: pb.names[j].clone(),
            parameter: v,
            airspeed: v,
            mach: sp.mach,
            qbar: sp.qbar,
            frequency_hz: im.abs() / (2.0 * std::f64::consts::PI),
            eigenvalue: (0.0, im.abs()),
            bracket: (lo.0, hi.0),
            bisections: steps,
            flight_mechanics: false,
            dominant_mode: pb.names[j].strip_prefix("elastic: ").map(String::from),
            eigenvector: Vec::new(),
        });
    }
    // Static divergence: sign change of det(K - qbar Re Q(0)).
    let d0 = pb.det_static(speeds[0]);
    if let Some(s) = (1..speeds.len()).find(|&s| pb.det_static(speeds[s]).signum() != d0.signum()) {
        // det(K - qbar Re Q(0)) costs one small determinant: bisect to round-off (not only to
        // the tolerance) and take the zero of the secant in the final bracket, so the speed
        // is the root itself, not a bracket point.
        let (mut lo, mut hi) = (speeds[s - 1], speeds[s]);
        let (mut dlo, mut dhi) = (pb.det_static(lo), pb.det_static(hi));
        let mut steps = 0;
        while hi - lo > 1e-13 * hi && steps < 100 {
            let mid = 0.5 * (lo + hi);
            let dm = pb.det_static(mid);
            if dm.signum() == d0.signum() {
                (lo, dlo) = (mid, dm);
            } else {
                (hi, dhi) = (mid, dm);
            }
            steps += 1;
        }
        let v = if dhi != dlo && dlo.is_finite() && dhi.is_finite() {
            (lo + (hi - lo) * dlo / (dlo - dhi)).clamp(lo, hi)
        } else {
            0.5 * (lo + hi)
        };
        // The diverging mode: largest share of the eigenvector of the eigenvalue nearest zero.
        let qd = 0.5 * pb.rho * v * v;
        let q0 = pb.q.eval(0.0, v / pb.a_sound);
        let n = pb.structure.n_dof();
        let a = Mat::from_fn(n, n, |i, k| {
            pb.structure.stiffness[(i, k)] - qd * q0[(i, k)].re
        });
        let dominant = a.eigen().ok().and_then(|e| {
            let s = e.S();
            let u = e.U();
            let kmin = (0..n).min_by(|&x, &y| s[x].norm().total_cmp(&s[y].norm()))?;
            let imax = (0..n).max_by(|&x, &y| {
                (u[(x, kmin)].norm_sqr() * pb.structure.mass[(x, x)])
                    .total_cmp(&(u[(y, kmin)].norm_sqr() * pb.structure.mass[(y, y)]))
            })?;
            Some(file_names[imax].clone())
        });
        let divergence_mode = dominant
            .as_ref()
            .map(|d| format!("elastic: {d}"))
            .unwrap_or_else(|| "static".into());
        let sp = point(v);
        instabilities.push(Instability {
            kind: InstabilityKind::Divergence,
            mode: divergence_mode.clone(),
            track: divergence_mode,
            parameter: v,
            airspeed: v,
            mach: sp.mach,
            qbar: sp.qbar,
            frequency_hz: 0.0,
            eigenvalue: (0.0, 0.0),
            bracket: (lo, hi),
            bisections: steps,
            flight_mechanics: false,
            dominant_mode: dominant,
            eigenvector: Vec::new(),
        });
    }
    instabilities.sort_by(|a, b| a.parameter.total_cmp(&b.parameter));
    let outside = pb.q.outside_evaluations();
    if outside > 0 {
        warnings.push(format!(
            "{outside} evaluations of Q(ik) outside the tabulated k range [{}, {}] (linear extrapolation of the spline); extend the table or raise the lowest speed",
            pb.q.k_range.0, pb.q.k_range.1
        ));
    }
    let unconverged = roots.iter().flatten().filter(|r| !r.converged).count();
    if unconverged > 0 {
        warnings.push(format!("{unconverged} p-k roots did not converge in k"));
    }
    let modes = (0..nm)
        .map(|j| TrackedMode {
            name: pb.names[j].clone(),
            values: roots.iter().map(|r| val(&r[j])).collect(),
        })
        .collect();
    Ok(FlutterResult {
        parameter: SweepParameter::Airspeed,
        clamped: true,
        altitude: opts.altitude,
        tolerance: opts.tolerance,
        points: speeds.iter().map(|&v| point(v)).collect(),
        modes,
        instabilities,
        unstable_at_start,
        states: file_names,
        warnings,
        skipped: Vec::new(),
        eigensolver: super::EigenCount::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_spline_reproduces_a_cubic_inside_and_is_linear_outside() {
        // A natural spline through a straight line is the line.
        let k: Vec<f64> = (0..6).map(|i| i as f64 * 0.2).collect();
        let y: Vec<f64> = k.iter().map(|x| 3.0 * x - 1.0).collect();
        let s = spline_second(&k, &y);
        for x in [0.05, 0.33, 0.99, 1.5] {
            assert!((spline_eval(&k, &y, &s, x) - (3.0 * x - 1.0)).abs() < 1e-12);
        }
        // A smooth function is interpolated to O(h^4) inside.
        let k: Vec<f64> = (0..41).map(|i| i as f64 * 0.025).collect();
        let y: Vec<f64> = k.iter().map(|x| (2.0 * x).sin()).collect();
        let s = spline_second(&k, &y);
        let e = spline_eval(&k, &y, &s, 0.5123) - (2.0 * 0.5123f64).sin();
        assert!(e.abs() < 1e-6, "{e}");
    }
}
