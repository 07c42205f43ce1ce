//! End-to-end Nastran import (issue 15 item 6): a small finite-element cantilever wing built
//! here, written out as Nastran would, imported with `flexair import nastran` and analysed.
//!
//! - Structure: 4 Euler-Bernoulli beam elements along the span (basic frame x aft, y right =
//!   span, z up; per node w = T3, dw/dy = R1, twist theta = R2), bending (EI) and torsion (GJ),
//!   consistent mass (m, I_alpha about the elastic axis) with the bending-torsion inertial
//!   coupling of a centre of gravity aft of the elastic axis, all element matrices by 4-point
//!   Gauss quadrature of the cubic Hermite (w) and linear (theta) shape functions; root
//!   clamped. Modes by Cholesky reduction and Jacobi rotations, normalized to a largest
//!   component of 1 (Nastran's NORM=MAX), so the generalized masses are not 1.
//! - Aerodynamics: strip theory with Theodorsen's lift and moment per unit span (Hodges and
//!   Pierce), C(k) by R. T. Jones's approximation 1 - 0.165/(1 - 0.0455 i/k) - 0.335/(1 - 0.3
//!   i/k) (a rational function: the table is a smooth, physically shaped Q(ik)), integrated
//!   over the same Gauss points with the modes' FE interpolation: QHH_ij = int (L_j w_i +
//!   M_j theta_i) dy / qbar, at 9 reduced frequencies k = omega b / V.
//! - Written out: a SOL 103 F06 listing (eigenvalue table and eigenvectors, 7 significant digits
//!   as Nastran prints them, Fortran exponents) and an ASCII OP4 file with one complex QHH
//!   matrix per k (16 digits), MKAERO k in Nastran's convention k = omega c / (2V) with
//!   REFC = c = 2 b.
//! - Shipped: the F06 and OP4 files are also in tests/fixtures/nastran_beam (docs/nastran.md's
//!   example runs on them); the test checks that they are what the generator writes.
//! - Compared: the imported file against the same model written directly in TOML here (inline
//!   matrices, from the generator's numbers rounded as the F06 prints them): `flexair flutter`
//!   state space and p-k (flutter and divergence, and every eigenvalue of the sweep in the
//!   JSON) to 1e-9 relative. The direct file's frequencies are sqrt(eigenvalue) / 2 pi of the
//!   printed eigenvalue, computed here.

use std::path::{Path, PathBuf};
use std::process::Command;

const N_EL: usize = 4;
const SPAN: f64 = 6.096; // m (Goland wing)
const CHORD: f64 = 1.8288; // m
const EI: f64 = 9.77e6; // N m^2
const GJ: f64 = 0.987e6; // N m^2
const M_L: f64 = 35.71; // kg/m
const I_ALPHA: f64 = 8.64; // kg m^2/m about the elastic axis
const X_CG: f64 = 0.18288; // m, CG aft of the elastic axis
const A_EA: f64 = -0.34; // elastic axis, semichords aft of mid-chord
const RHO: f64 = 1.225; // sea level, kg/m^3 (the flutter runs' --altitude 0)
const N_MODES: usize = 4;
const KS: [f64; 9] = [0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.2];

type Mat = Vec<Vec<f64>>;

fn zeros(n: usize, m: usize) -> Mat {
    vec![vec![0.0; m]; n]
}

/// Gauss-Legendre, 4 points on [0, 1].
fn gauss4() -> [(f64, f64); 4] {
    let a = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let b = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let wa = (18.0 + 30f64.sqrt()) / 36.0;
    let wb = (18.0 - 30f64.sqrt()) / 36.0;
    [(-b, wb), (-a, wa), (a, wa), (b, wb)].map(|(x, w)| ((x + 1.0) / 2.0, w / 2.0))
}

/// Cubic Hermite functions on an element of length l at s in [0, 1] (w1, phi1, w2, phi2): values
/// and second derivatives in y.
fn hermite(s: f64, l: f64) -> ([f64; 4], [f64; 4]) {
    let n = [
        1.0 - 3.0 * s * s + 2.0 * s * s * s,
        l * (s - 2.0 * s * s + s * s * s),
        3.0 * s * s - 2.0 * s * s * s,
        l * (-s * s + s * s * s),
    ];
    let d2 = [
        (-6.0 + 12.0 * s) / (l * l),
        (-4.0 + 6.0 * s) / l,
        (6.0 - 12.0 * s) / (l * l),
        (-2.0 + 6.0 * s) / l,
    ];
    (n, d2)
}

/// Global DOF of node `node` (1..=N_EL; the root node 0 is clamped), component c: 0 w, 1 phi,
/// 2 theta.
fn dof(node: usize, c: usize) -> Option<usize> {
    (node > 0).then(|| 3 * (node - 1) + c)
}

/// The element's (w-part, theta-part) interpolation at s: w = sum nw[i] q[dw[i]], theta
/// = sum nt[i] q[dt[i]].
struct Interp {
    w: Vec<(Option<usize>, f64)>,
    w2: Vec<(Option<usize>, f64)>,
    t: Vec<(Option<usize>, f64)>,
    t1: Vec<(Option<usize>, f64)>,
}

fn interp(e: usize, s: f64) -> Interp {
    let l = SPAN / N_EL as f64;
    let (n, d2) = hermite(s, l);
    let wd = [dof(e, 0), dof(e, 1), dof(e + 1, 0), dof(e + 1, 1)];
    let td = [dof(e, 2), dof(e + 1, 2)];
    Interp {
        w: wd.iter().copied().zip(n).collect(),
        w2: wd.iter().copied().zip(d2).collect(),
        t: td.iter().copied().zip([1.0 - s, s]).collect(),
        t1: td.iter().copied().zip([-1.0 / l, 1.0 / l]).collect(),
    }
}

fn add_outer(m: &mut Mat, a: &[(Option<usize>, f64)], b: &[(Option<usize>, f64)], f: f64) {
    for &(i, x) in a {
        for &(j, y) in b {
            if let (Some(i), Some(j)) = (i, j) {
                m[i][j] += f * x * y;
            }
        }
    }
}

/// Global mass and stiffness (3 N_EL DOFs).
fn beam() -> (Mat, Mat) {
    let n = 3 * N_EL;
    let (mut mm, mut kk) = (zeros(n, n), zeros(n, n));
    let l = SPAN / N_EL as f64;
    let s_alpha = M_L * X_CG;
    for e in 0..N_EL {
        for (s, w) in gauss4() {
            let p = interp(e, s);
            let f = w * l;
            add_outer(&mut kk, &p.w2, &p.w2, f * EI);
            add_outer(&mut kk, &p.t1, &p.t1, f * GJ);
            add_outer(&mut mm, &p.w, &p.w, f * M_L);
            add_outer(&mut mm, &p.t, &p.t, f * I_ALPHA);
            // A point x aft of the elastic axis moves w - x theta: T = 1/2 (m w'^2 - 2 S w' theta' + I theta'^2).
            add_outer(&mut mm, &p.w, &p.t, -f * s_alpha);
            add_outer(&mut mm, &p.t, &p.w, -f * s_alpha);
        }
    }
    (mm, kk)
}

/// Symmetric eigenproblem K x = lambda M x: (ascending eigenvalues, eigenvectors as columns).
fn eig(m: &Mat, k: &Mat) -> (Vec<f64>, Mat) {
    let n = m.len();
    // Cholesky M = L L^T.
    let mut l = zeros(n, n);
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = m[i][j] - (0..j).map(|p| l[i][p] * l[j][p]).sum::<f64>();
            l[i][j] = if i == j { s.sqrt() } else { s / l[j][j] };
        }
    }
    // Linv by forward substitution.
    let mut li = zeros(n, n);
    for c in 0..n {
        for i in 0..n {
            let e = if i == c { 1.0 } else { 0.0 };
            let s: f64 = e - (0..i).map(|p| l[i][p] * li[p][c]).sum::<f64>();
            li[i][c] = s / l[i][i];
        }
    }
    // A = Linv K Linv^T.
    let mut a = zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            a[i][j] = (0..n)
                .map(|p| li[i][p] * (0..n).map(|q| k[p][q] * li[j][q]).sum::<f64>())
                .sum();
        }
    }
    let mut v = zeros(n, n);
    for (i, r) in v.iter_mut().enumerate() {
        r[i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-30 * (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>() {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for r in 0..n {
                    let (arp, arq) = (a[r][p], a[r][q]);
                    a[r][p] = c * arp - s * arq;
                    a[r][q] = s * arp + c * arq;
                }
                for r in 0..n {
                    let (apr, aqr) = (a[p][r], a[q][r]);
                    a[p][r] = c * apr - s * aqr;
                    a[q][r] = s * apr + c * aqr;
                }
                for r in 0..n {
                    let (vrp, vrq) = (v[r][p], v[r][q]);
                    v[r][p] = c * vrp - s * vrq;
                    v[r][q] = s * vrp + c * vrq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    let lam: Vec<f64> = order.iter().map(|&i| a[i][i]).collect();
    // x = Linv^T y.
    let mut x = zeros(n, n);
    for (c, &o) in order.iter().enumerate() {
        for i in 0..n {
            x[i][c] = (0..n).map(|p| li[p][i] * v[p][o]).sum();
        }
    }
    (lam, x)
}

/// R. T. Jones's approximation of Theodorsen's function.
fn theodorsen(k: f64) -> (f64, f64) {
    if k == 0.0 {
        return (1.0, 0.0);
    }
    // 1 / (1 - i a / k) = (1 + i a/k) / (1 + (a/k)^2)
    let term = |c: f64, a: f64| {
        let r = a / k;
        let d = 1.0 + r * r;
        (c / d, c * r / d)
    };
    let (r1, i1) = term(0.165, 0.0455);
    let (r2, i2) = term(0.335, 0.3);
    (1.0 - r1 - r2, -i1 - i2)
}

#[derive(Clone, Copy)]
struct C(f64, f64);
impl std::ops::Add for C {
    type Output = C;
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
}
impl std::ops::Mul for C {
    type Output = C;
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
}
impl std::ops::Mul<C> for f64 {
    type Output = C;
    fn mul(self, o: C) -> C {
        C(self * o.0, self * o.1)
    }
}

/// Strip-theory QHH at reduced frequency k (b = CHORD / 2), modes as columns of `x` (first
/// N_MODES): (real, imag), N_MODES x N_MODES.
fn qhh(x: &Mat, k: f64) -> (Mat, Mat) {
    let b = CHORD / 2.0;
    let a = A_EA;
    let (cr, ci) = theodorsen(k);
    let cc = C(cr, ci);
    let ik = C(0.0, k);
    let pi = std::f64::consts::PI;
    let l = SPAN / N_EL as f64;
    let (mut re, mut im) = (zeros(N_MODES, N_MODES), zeros(N_MODES, N_MODES));
    let val = |v: &[(Option<usize>, f64)], mode: usize| -> f64 {
        v.iter()
            .filter_map(|&(d, s)| d.map(|d| s * x[d][mode]))
            .sum()
    };
    for e in 0..N_EL {
        for (s, w) in gauss4() {
            let p = interp(e, s);
            let f = w * l;
            for j in 0..N_MODES {
                // Motion of mode j: plunge h = -w (down), pitch alpha = theta (nose up).
                let h = C(-val(&p.w, j), 0.0);
                let al = C(val(&p.t, j), 0.0);
                // Theodorsen (Hodges & Pierce), divided by qbar = rho V^2 / 2, omega = k V / b.
                let circ = ik * h + b * al + (b * (0.5 - a)) * (ik * al);
                let lift = (2.0 * pi) * ((-k * k) * h + b * (ik * al) + (k * k * b * a) * al)
                    + (4.0 * pi) * (cc * circ);
                let moment = (2.0 * pi)
                    * ((-k * k * b * a) * h
                        + (-b * b * (0.5 - a)) * (ik * al)
                        + (k * k * b * b * (0.125 + a * a)) * al)
                    + (4.0 * pi * b * (a + 0.5)) * (cc * circ);
                for i in 0..N_MODES {
                    // Virtual work: lift (up) on w_i, moment (nose up) on theta_i.
                    let g = val(&p.w, i) * lift + val(&p.t, i) * moment;
                    re[i][j] += f * g.0;
                    im[i][j] += f * g.1;
                }
            }
        }
    }
    (re, im)
}

/// Nastran's E13.6-style real: `-1.234567E+03`.
fn fe(x: f64) -> String {
    let s = format!("{x:.6E}");
    let (m, e) = s.split_once('E').unwrap();
    let e: i32 = e.parse().unwrap();
    format!("{m}E{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

fn printed(x: f64) -> f64 {
    fe(x).parse().unwrap()
}

struct Data {
    lambda: Vec<f64>,
    gmass: Vec<f64>,
    /// Per mode, per node 0..=N_EL: [T1..R3] as printed.
    shapes: Vec<Vec<[f64; 6]>>,
    q: Vec<(Mat, Mat)>,
}

fn generate() -> Data {
    let (mm, kk) = beam();
    let (lam, mut x) = eig(&mm, &kk);
    let n = mm.len();
    // NORM=MAX: the largest component 1.
    for c in 0..n {
        let big = (0..n)
            .map(|i| x[i][c])
            .max_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap();
        for r in x.iter_mut() {
            r[c] /= big;
        }
    }
    let mut gmass = Vec::new();
    for c in 0..N_MODES {
        let g: f64 = (0..n)
            .map(|i| x[i][c] * (0..n).map(|j| mm[i][j] * x[j][c]).sum::<f64>())
            .sum();
        gmass.push(g);
    }
    let shapes = (0..N_MODES)
        .map(|c| {
            (0..=N_EL)
                .map(|node| {
                    let g = |comp| dof(node, comp).map(|d| printed(x[d][c])).unwrap_or(0.0);
                    [0.0, 0.0, g(0), g(1), g(2), 0.0]
                })
                .collect()
        })
        .collect();
    let q = KS.iter().map(|&k| qhh(&x, k)).collect();
    Data {
        lambda: lam[..N_MODES].to_vec(),
        gmass,
        shapes,
        q,
    }
}

fn grid_id(node: usize) -> usize {
    100 + node
}

fn grid_xyz(node: usize) -> [f64; 3] {
    [0.0, node as f64 * SPAN / N_EL as f64, 0.0]
}

/// The F06 text of the modes (two pages of eigenvectors per mode: the page break is read too).
fn f06(d: &Data) -> String {
    let mut s = String::new();
    s += "1    BEAM WING                                                 DECEMBER  18, 2026  MSC Nastran   PAGE     1\n";
    s += "0                                                                                                SUBCASE 1\n";
    s += "                                              R E A L   E I G E N V A L U E S\n";
    s += "   MODE    EXTRACTION      EIGENVALUE            RADIANS             CYCLES            GENERALIZED         GENERALIZED\n";
    s += "    NO.       ORDER                                                                       MASS              STIFFNESS\n";
    for i in 0..N_MODES {
        let lam = printed(d.lambda[i]);
        let w = lam.sqrt();
        s += &format!(
            "{:>9}{:>10}{:>20}{:>20}{:>20}{:>20}{:>20}\n",
            i + 1,
            i + 1,
            fe(lam),
            fe(w),
            fe(w / (2.0 * std::f64::consts::PI)),
            fe(d.gmass[i]),
            fe(lam * d.gmass[i])
        );
    }
    let mut page = 2;
    for i in 0..N_MODES {
        let lam = printed(d.lambda[i]);
        for (half, nodes) in [(0, 0..3), (1, 3..N_EL + 1)] {
            let _ = half;
            s += &format!(
                "1    BEAM WING                                                                                    PAGE {page:>5}\n"
            );
            page += 1;
            s += &format!("      EIGENVALUE = {}\n", fe(lam));
            s += &format!(
                "          CYCLES = {}         R E A L   E I G E N V E C T O R   N O . {:>10}\n",
                fe(lam.sqrt() / (2.0 * std::f64::consts::PI)),
                i + 1
            );
            s += "      POINT ID.   TYPE          T1             T2             T3             R1             R2             R3\n";
            for node in nodes {
                let v = d.shapes[i][node];
                s += &format!("{:>17}      G", grid_id(node));
                for c in v {
                    s += &format!("   {}", fe(c));
                }
                s += "\n";
            }
        }
    }
    s
}

/// ASCII OP4, dense complex double, one matrix per k.
fn op4(d: &Data) -> String {
    let mut s = String::new();
    let lines = |r: &[f64]| -> String {
        r.chunks(3)
            .map(|c| {
                c.iter()
                    .map(|v| format!("{:>23}", format!("{v:.16E}")))
                    .collect::<String>()
                    + "\n"
            })
            .collect()
    };
    for (re, im) in &d.q {
        let n = re.len();
        s += &format!("{n:8}{n:8}{:8}{:8}{:<8}1P,3E23.16\n", 2, 4, "QHH");
        for j in 0..n {
            let vals: Vec<f64> = (0..n).flat_map(|i| [re[i][j], im[i][j]]).collect();
            s += &format!("{:8}{:8}{:8}\n", j + 1, 1, 2 * vals.len());
            s += &lines(&vals);
        }
        s += &format!("{:8}{:8}{:8}\n", n + 1, 1, 1);
        s += &lines(&[1.0]);
    }
    s
}

fn toml_mat(m: &Mat) -> String {
    let rows: Vec<String> = m
        .iter()
        .map(|r| {
            format!(
                "[{}]",
                r.iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

fn v3(v: [f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// The same model written directly: clamped, body axes ((x, y, z) -> (-x, y, -z) of the
/// basic frame), inline Q(ik).
fn direct_toml(d: &Data) -> String {
    let body = |v: [f64; 3]| [0.0 - v[0], v[1], 0.0 - v[2]];
    let mut s = String::from(
        "kind = \"clamped\"\n\n[metadata]\nname = \"beam\"\nprovenance = \"crates/flexair-cli/tests/nastran_beam.rs\"\n\n",
    );
    for node in 0..=N_EL {
        s += &format!(
            "[points.grid_{}]\nposition_m = {}\n\n",
            grid_id(node),
            v3(body(grid_xyz(node)))
        );
    }
    for i in 0..N_MODES {
        let lam = printed(d.lambda[i]);
        s += &format!(
            "[[modes]]\nname = \"mode_{}\"\nfrequency_hz = {:?}\ndamping_ratio = 0.0\ngeneralized_mass_kg = {:?}\nsymmetry = \"symmetric\"\n",
            i + 1,
            lam.sqrt() / (2.0 * std::f64::consts::PI),
            printed(d.gmass[i])
        );
        for node in 0..=N_EL {
            let v = d.shapes[i][node];
            s += &format!(
                "shapes.grid_{} = {{ translation = {}, rotation = {} }}\n",
                grid_id(node),
                v3(body([v[0], v[1], v[2]])),
                v3(body([v[3], v[4], v[5]]))
            );
        }
        s += "\n";
    }
    let names: Vec<String> = (1..=N_MODES).map(|i| format!("\"mode_{i}\"")).collect();
    s += &format!(
        "[gaf]\nreference_semichord_m = {:?}\noutputs = [{}]\ninputs = [{}]\n\n[gaf.unsteady]\nkind = \"roger\"\n\n",
        CHORD / 2.0,
        names.join(", "),
        names.join(", ")
    );
    s += &format!(
        "[[gaf.unsteady.tabulated]]\nmach = 0.0\nk = [{}]\n",
        KS.iter()
            .map(|k| format!("{k:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s += &format!(
        "real = [{}]\n",
        d.q.iter()
            .map(|(r, _)| toml_mat(r))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s += &format!(
        "imag = [{}]\n",
        d.q.iter()
            .map(|(_, i)| toml_mat(i))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

fn flexair(dir: &Path, args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_flexair"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run flexair");
    assert!(
        o.status.success(),
        "flexair {args:?}\nstdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexair-beam-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every number of two JSON values equal to `tol` relative (strings, which name the files,
/// are not compared); the paths compared are counted.
fn same_numbers(a: &serde_json::Value, b: &serde_json::Value, path: &str, tol: f64, n: &mut usize) {
    use serde_json::Value as V;
    match (a, b) {
        (V::Number(x), V::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= tol * x.abs().max(y.abs()).max(1e-300),
                "{path}: {x} vs {y}"
            );
            *n += 1;
        }
        (V::Array(x), V::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: lengths");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                same_numbers(x, y, &format!("{path}[{i}]"), tol, n);
            }
        }
        (V::Object(x), V::Object(y)) => {
            let kx: Vec<_> = x.keys().collect();
            let ky: Vec<_> = y.keys().collect();
            assert_eq!(kx, ky, "{path}: keys");
            for (k, v) in x {
                same_numbers(v, &y[k], &format!("{path}.{k}"), tol, n);
            }
        }
        (V::String(_), V::String(_)) => {}
        (x, y) => assert_eq!(x, y, "{path}"),
    }
}

#[test]
fn imported_fe_beam_gives_the_flutter_and_divergence_of_the_direct_toml() {
    let d = generate();
    // The beam is what it claims: the first bending frequency within 5 % of the continuous
    // cantilever's (1.875^2 sqrt(EI / m) / (2 pi L^2); the inertial coupling lowers it a little).
    let f1 = d.lambda[0].sqrt() / (2.0 * std::f64::consts::PI);
    let f_cont =
        1.875104f64.powi(2) * (EI / M_L).sqrt() / (2.0 * std::f64::consts::PI * SPAN * SPAN);
    assert!((f1 / f_cont - 1.0).abs() < 0.05, "{f1} vs {f_cont}");

    let dd = dir("e2e");
    let (f06_text, op4_text) = (f06(&d), op4(&d));
    std::fs::write(dd.join("beam.f06"), &f06_text).unwrap();
    std::fs::write(dd.join("qhh.op4"), &op4_text).unwrap();
    // The copy in tests/fixtures/nastran_beam (the example of docs/nastran.md, 10 kB) is what
    // this generator writes; FLEXAIR_WRITE_NASTRAN_FIXTURE=1 rewrites it.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/nastran_beam");
    if std::env::var_os("FLEXAIR_WRITE_NASTRAN_FIXTURE").is_some() {
        std::fs::create_dir_all(&fixture).unwrap();
        std::fs::write(fixture.join("beam.f06"), &f06_text).unwrap();
        std::fs::write(fixture.join("qhh.op4"), &op4_text).unwrap();
    }
    for (name, text) in [("beam.f06", &f06_text), ("qhh.op4", &op4_text)] {
        let shipped = std::fs::read_to_string(fixture.join(name)).unwrap_or_default();
        assert!(
            shipped == *text,
            "tests/fixtures/nastran_beam/{name} is not what the generator writes (FLEXAIR_WRITE_NASTRAN_FIXTURE=1 rewrites it)"
        );
    }
    std::fs::write(dd.join("direct.toml"), direct_toml(&d)).unwrap();
    let mut args: Vec<String> = [
        "import", "nastran", "--f06", "beam.f06", "--op4", "qhh.op4", "--refc",
    ]
    .map(String::from)
    .to_vec();
    args.push(format!("{:?}", CHORD));
    args.push("--mkaero".into());
    // Nastran's k = omega c / (2V) is the same number as flexair's omega b / V with b = c / 2.
    args.push(format!(
        "0.0:{}",
        KS.iter()
            .map(|k| format!("{k:?}"))
            .collect::<Vec<_>>()
            .join(",")
    ));
    for node in 0..=N_EL {
        let p = grid_xyz(node);
        args.push("--grid-xyz".into());
        args.push(format!(
            "{}={:?},{:?},{:?}",
            grid_id(node),
            p[0],
            p[1],
            p[2]
        ));
    }
    args.extend(["--name", "beam", "--out", "imported.toml"].map(String::from));
    let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let out = flexair(&dd, &a);
    assert!(out.contains("GAF referencing the OP4 file"), "{out}");
    let text = std::fs::read_to_string(dd.join("imported.toml")).unwrap();
    assert!(text.contains("index = 8, part = \"imag\""), "{text}");

    // The two files hold the same model.
    let imp = flexair_core::load_aircraft(&dd.join("imported.toml")).unwrap();
    let dir_ac = flexair_core::load_aircraft(&dd.join("direct.toml")).unwrap();
    assert_eq!(imp.source.spec.modes, dir_ac.source.spec.modes);
    assert_eq!(imp.source.spec.points, dir_ac.source.spec.points);
    let (gi, gd) = (
        imp.source.spec.gaf.as_ref().unwrap(),
        dir_ac.source.spec.gaf.as_ref().unwrap(),
    );
    assert_eq!(
        gi.unsteady.as_ref().unwrap().tabulated,
        gd.unsteady.as_ref().unwrap().tabulated
    );
    assert_eq!(gi.reference_semichord_m, CHORD / 2.0);

    // Flutter and divergence, state space and p-k, at sea level (rho = RHO).
    for method in ["ss", "pk"] {
        let run = |f: &str| -> serde_json::Value {
            let o = flexair(
                &dd,
                &[
                    "flutter",
                    f,
                    "--altitude",
                    "0",
                    "--speeds",
                    "40:400:10",
                    "--method",
                    method,
                    "--json",
                ],
            );
            serde_json::from_str(&o).unwrap()
        };
        let (ji, jd) = (run("imported.toml"), run("direct.toml"));
        for key in ["flutter_speed", "divergence_speed"] {
            assert!(
                ji[key].as_f64().is_some(),
                "{method}: no {key} found between 40 and 400 m/s: {ji}"
            );
        }
        // Sanity of the dataset (not the comparison): divergence at the strip-theory closed
        // form of the uniform clamped wing, q_D = pi^2 GJ / (4 L^2 c e 2 pi), e the distance
        // of the quarter chord ahead of the elastic axis (the FE torsion is slightly stiffer),
        // and flutter near Goland's 137 m/s (strip theory, Theodorsen).
        let e = (0.5 + A_EA) * CHORD / 2.0;
        let q_d = std::f64::consts::PI.powi(2) * GJ
            / (4.0 * SPAN * SPAN * CHORD * e * 2.0 * std::f64::consts::PI);
        let v_d = (2.0 * q_d / RHO).sqrt();
        let div = ji["divergence_speed"].as_f64().unwrap();
        assert!(
            (div / v_d - 1.0).abs() < 0.02,
            "{method}: divergence {div} vs {v_d}"
        );
        let vf = ji["flutter_speed"].as_f64().unwrap();
        assert!((vf / 137.0 - 1.0).abs() < 0.05, "{method}: flutter {vf}");
        let mut n = 0;
        same_numbers(&ji, &jd, method, 1e-9, &mut n);
        assert!(n > 100, "{method}: only {n} numbers compared");
        eprintln!(
            "{method}: flutter {} m/s at {} Hz, divergence {} m/s ({n} numbers equal)",
            ji["flutter_speed"], ji["flutter_frequency_hz"], ji["divergence_speed"]
        );
    }
}
