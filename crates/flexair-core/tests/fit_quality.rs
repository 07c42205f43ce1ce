//! Issue 15, item 8: GAF fits you can trust. The default (automatic) Roger fit of every
//! shipped file with tabulated Q(ik) gives a state-space flutter speed and frequency within
//! 0.3 % of p-k on the same table, and a wide table does not degrade it once the fit range is
//! limited (`gaf.unsteady.fit.k_max`).
//!
//! Reference: p-k on the tabulated Q(ik) (natural cubic spline in k, no RFA,
//! `flutter::pk`), on the same clamped sweep (`flutter --method both`). The shipped files with
//! tabulated GAFs are the typical-section fixtures (`aircraft/*.toml` have quasi-steady GAFs
//! only); each is analysed with its stored fit and `fit` settings removed, so the model is
//! built from the default fit on load.
//!
//! The test prints the fit-quality table of docs/flutter.md (`cargo test -p flexair-core
//! --test fit_quality -- --nocapture`).

use flexair_aero::typical_section::{Aerodynamics, TypicalSection};
use flexair_core::LoadedAircraft;
use flexair_core::atmosphere::Atmosphere;
use flexair_core::flutter::FlutterOptions;
use flexair_core::flutter::job::{self, FlutterJob, Method, Speeds};
use flexair_core::load_aircraft_str;
use flexair_core::spec::load::Format;
use std::f64::consts::PI;

/// Agreement required between state space and p-k (speed and frequency).
const TOLERANCE: f64 = 3e-3;

fn root(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

/// The file without its stored models and without its `fit` settings: the default fit.
fn default_fit(path: &str) -> String {
    let text = std::fs::read_to_string(root(path)).unwrap();
    let a = text.find("# Roger fit at Mach").expect("stored models");
    let tail = text.find("\n[initial]").map_or("", |b| &text[b + 1..]);
    let out = format!("{}{}", &text[..a], tail);
    let fit = "fit = { lags = 4, exact_at_zero = true }\n";
    assert!(out.contains(fit));
    out.replace(fit, "")
}

struct Row {
    case: String,
    lags: Vec<f64>,
    v_ss: f64,
    v_pk: f64,
    f_ss: f64,
    f_pk: f64,
    k_pk: f64,
    err_k: f64,
    d_ss: Option<f64>,
    d_pk: Option<f64>,
}

impl Row {
    fn dv(&self) -> f64 {
        self.v_ss / self.v_pk - 1.0
    }
    fn df(&self) -> f64 {
        self.f_ss / self.f_pk - 1.0
    }
    fn print(&self) {
        let roots: Vec<String> = self.lags.iter().map(|b| format!("{b:.4}")).collect();
        let div = match (self.d_ss, self.d_pk) {
            (Some(s), Some(p)) => format!("{s:.3} / {p:.3} ({:+.4} %)", 100.0 * (s / p - 1.0)),
            _ => format!("{:?} / {:?}", self.d_ss, self.d_pk),
        };
        println!(
            "| {} | {} [{}] | {:.3} / {:.3} ({:+.3} %) | {:.4} / {:.4} ({:+.3} %) | {:.4} | {:.2e} | {} |",
            self.case,
            self.lags.len(),
            roots.join(", "),
            self.v_ss,
            self.v_pk,
            100.0 * self.dv(),
            self.f_ss,
            self.f_pk,
            100.0 * self.df(),
            self.k_pk,
            self.err_k,
            div
        );
    }
}

/// `flutter --method both` over 94 to 201 m/s at sea level, and the fit error at p-k's
/// flutter k.
fn compare(case: &str, text: &str) -> Row {
    let a: LoadedAircraft = load_aircraft_str("fit_quality.toml", text, Format::Toml).unwrap();
    let speeds: Vec<f64> = (0..=54).map(|i| 94.0 + 2.0 * i as f64).collect();
    let r = job::run(
        &a,
        &FlutterJob {
            method: Method::Both,
            speeds: Speeds::True(speeds),
            gain_sweep: None,
            open_loop: false,
            options: FlutterOptions::at_altitude(0.0),
            worst_case: vec![],
            verify: None,
        },
    )
    .unwrap();
    let pk = r.pk.as_ref().unwrap();
    let (ss_f, pk_f) = (r.result.flutter().unwrap(), pk.flutter().unwrap());
    let gaf = a.source.spec.gaf.as_ref().unwrap();
    let b = gaf.reference_semichord_m;
    let k_pk = 2.0 * PI * pk_f.frequency_hz * b / pk_f.airspeed;
    let o = flexair_core::unsteady_fit::fit_with(gaf, &[k_pk]).unwrap();
    let node = &o.reports[0];
    Row {
        case: case.to_string(),
        lags: node.lag_roots.clone(),
        v_ss: ss_f.airspeed,
        v_pk: pk_f.airspeed,
        f_ss: ss_f.frequency_hz,
        f_pk: pk_f.frequency_hz,
        k_pk,
        err_k: node.focus.last().unwrap().error,
        d_ss: r.result.divergence().map(|d| d.airspeed),
        d_pk: pk.divergence().map(|d| d.airspeed),
    }
}

fn header() {
    println!(
        "| case | lags [roots] | flutter speed m/s: state space / p-k | flutter frequency Hz: state space / p-k | p-k flutter k | fit error at that k | divergence m/s: state space / p-k |"
    );
    println!("|---|---|---|---|---|---|---|");
}

#[test]
fn the_default_fit_agrees_with_pk_on_every_shipped_table() {
    header();
    let mut rows = Vec::new();
    for path in [
        "tests/fixtures/typical_section.toml",
        "tests/fixtures/typical_section_clamped.toml",
    ] {
        let row = compare(path, &default_fit(path));
        row.print();
        rows.push(row);
    }
    // The fit focused on p-k's flutter k (`fit.focus_k`, what `fit-aero --pk-altitude
    // --pk-speeds` does).
    let path = "tests/fixtures/typical_section.toml";
    let focused = default_fit(path).replace(
        "kind = \"roger\"\n",
        &format!(
            "kind = \"roger\"\nfit = {{ focus_k = [{:?}] }}\n",
            rows[0].k_pk
        ),
    );
    // `check` (the note of the fit on load) names the choice and the error at the focus.
    let a = load_aircraft_str("focused.toml", &focused, Format::Toml).unwrap();
    let note = &a.model.notes[0];
    assert!(note.contains("lags chosen automatically"), "{note}");
    assert!(note.contains(&format!("at k = {}", rows[0].k_pk)), "{note}");
    let row = compare(
        "typical_section.toml, fit.focus_k = p-k flutter k",
        &focused,
    );
    row.print();
    rows.push(row);
    for r in &rows {
        assert!(r.lags.len() >= 2, "{}: {:?}", r.case, r.lags);
        assert!(
            r.dv().abs() < TOLERANCE,
            "{}: speed {:+.4e}",
            r.case,
            r.dv()
        );
        assert!(
            r.df().abs() < TOLERANCE,
            "{}: frequency {:+.4e}",
            r.case,
            r.df()
        );
        // Divergence: A0 = Q(0) exactly, so both find the same static divergence.
        let (s, p) = (r.d_ss.unwrap(), r.d_pk.unwrap());
        assert!(
            (s / p - 1.0).abs() < 1e-4,
            "{}: divergence {s} vs {p}",
            r.case
        );
    }
    // The fixture's explicit 4-lag fit stays as it was (the user's choice is kept): 0.33 %.
    let explicit = std::fs::read_to_string(root("tests/fixtures/typical_section.toml")).unwrap();
    let row = compare("typical_section.toml, stored fit (lags = 4)", &explicit);
    row.print();
    assert_eq!(row.lags, vec![0.068, 0.272, 0.612, 1.088]);
    assert!(row.dv().abs() > TOLERANCE, "{:+.4e}", row.dv());
}

/// In-vacuo normal modes of the section (as tests/flutter.rs generates the fixture): shapes
/// in xi = [h/b, theta] with largest component 1, lower first.
fn normal_modes(ts: &TypicalSection) -> [[f64; 2]; 2] {
    let s = ts.structure().unwrap();
    let (m11, m12, m22) = (s.mass[(0, 0)], s.mass[(0, 1)], s.mass[(1, 1)]);
    let (k1, k2) = (s.stiffness[(0, 0)], s.stiffness[(1, 1)]);
    let a = m11 * m22 - m12 * m12;
    let b = -(k1 * m22 + k2 * m11);
    let c = k1 * k2;
    let d = (b * b - 4.0 * a * c).sqrt();
    [(-b - d) / (2.0 * a), (-b + d) / (2.0 * a)].map(|l| {
        let phi = [l * m12, k1 - l * m11];
        let big = if phi[0].abs() >= phi[1].abs() {
            phi[0]
        } else {
            phi[1]
        };
        [phi[0] / big, phi[1] / big]
    })
}

/// The modal Q(ik) = Phi^T Q(ik) Phi of the section (exact Theodorsen), as (real, imag) rows.
fn modal_q(k: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let ts = TypicalSection {
        b: 1.0,
        omega_theta: 2.0 * PI * 10.0,
        rho: Atmosphere::new().at_geometric(0.0).density,
        ..TypicalSection::reference()
    };
    let phi = normal_modes(&ts);
    let q = ts.aero_matrix(k, Aerodynamics::Theodorsen);
    let m = |r: usize, c: usize| {
        let mut v = faer::c64::new(0.0, 0.0);
        for i in 0..2 {
            for j in 0..2 {
                v += q[(i, j)] * (phi[r][i] * phi[c][j]);
            }
        }
        v
    };
    let re = (0..2)
        .map(|r| (0..2).map(|c| m(r, c).re).collect())
        .collect();
    let im = (0..2)
        .map(|r| (0..2).map(|c| m(r, c).im).collect())
        .collect();
    (re, im)
}

fn toml_matrices(ms: &[Vec<Vec<f64>>]) -> String {
    let one = |m: &Vec<Vec<f64>>| {
        let rows: Vec<String> = m
            .iter()
            .map(|r| {
                let v: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
                format!("[{}]", v.join(", "))
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    format!("[{}]", ms.iter().map(one).collect::<Vec<_>>().join(", "))
}

#[test]
fn a_wide_table_does_not_degrade_the_fit_with_a_fit_range() {
    let base = default_fit("tests/fixtures/typical_section_clamped.toml");
    // The modal table written here reproduces the fixture's (the same modes and Theodorsen).
    let spec = load_aircraft_str("t.toml", &base, Format::Toml).unwrap();
    let t = &spec
        .source
        .spec
        .gaf
        .as_ref()
        .unwrap()
        .unsteady
        .as_ref()
        .unwrap()
        .tabulated[0];
    for (i, &k) in t.k.iter().enumerate() {
        let (re, im) = modal_q(k);
        for r in 0..2 {
            for c in 0..2 {
                assert!((re[r][c] - t.real[i][r][c]).abs() < 1e-12 * (1.0 + re[r][c].abs()));
                assert!((im[r][c] - t.imag[i][r][c]).abs() < 1e-12 * (1.0 + im[r][c].abs()));
            }
        }
    }
    // The same table extended to k = 4 (for p-k at low speeds, say).
    let mut k = t.k.clone();
    k.extend([1.25, 1.5, 2.0, 2.5, 3.0, 4.0]);
    let (re, im): (Vec<_>, Vec<_>) = k.iter().map(|&k| modal_q(k)).unzip();
    let lines: Vec<&str> = base.lines().collect();
    let mut wide = String::new();
    for l in &lines {
        let l = if l.starts_with("k = ") {
            format!("k = {k:?}")
        } else if l.starts_with("real = ") {
            format!("real = {}", toml_matrices(&re))
        } else if l.starts_with("imag = ") {
            format!("imag = {}", toml_matrices(&im))
        } else {
            l.to_string()
        };
        wide.push_str(&l);
        wide.push('\n');
    }
    let limited = wide.replace(
        "kind = \"roger\"\n",
        "kind = \"roger\"\nfit = { k_max = 1.0 }\n",
    );
    assert_ne!(limited, wide);
    header();
    let narrow = compare("table k <= 1", &base);
    narrow.print();
    let all = compare("table k <= 4, fit over all of it", &wide);
    all.print();
    let cut = compare("table k <= 4, fit k_max = 1", &limited);
    cut.print();
    // With the fit range the fit is that of the narrow table (p-k uses the wide table).
    assert_eq!(cut.lags, narrow.lags);
    assert!((cut.v_ss / narrow.v_ss - 1.0).abs() < 1e-9);
    assert!(cut.dv().abs() < TOLERANCE && cut.df().abs() < TOLERANCE);
    assert!(
        (cut.v_pk / narrow.v_pk - 1.0).abs() < 1e-5,
        "p-k on the wide table"
    );
}
