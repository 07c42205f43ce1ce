//! Continuous-turbulence loads in the frequency domain (`flexair turbulence`, CS 25.341(b);
//! docs/load-cases.md, *Continuous turbulence*).
//!
//! The linear model at a trim has disturbance inputs: the gust velocity (m/s) at each
//! aerodynamic zone z, which a frozen gust field reaches with the delay tau_z after the
//! reference point (tau_z = (x_ref - x_z) / V). For a gust w(t) at the reference point the
//! response of output y is
//!
//! H_y(omega) = sum_z G_{y,z}(i omega) e^{-i omega tau_z},  G = C (i omega I - A)^{-1} B_w + D_w
//!
//! ([`crate::freqresp::ModalResponse`]). With the one-sided temporal PSD Phi(omega) of unit
//! intensity (von Karman by default, scale length L = 762 m, [`TurbulenceModel`],
//! [`crate::components::wind::turbulence::temporal_psd`]):
//!
//! - A-bar_y = sqrt( int_0^inf |H_y|^2 Phi d omega )   (output unit per m/s),
//! - N0_y = (1 / 2 pi) sqrt( int omega^2 |H_y|^2 Phi d omega / int |H_y|^2 Phi d omega )  (Hz),
//! - limit loads P_y = P_1g,y +- U_sigma A-bar_y.
//!
//! The integrals are trapezoidal on a logarithmic grid f_1 .. f_N (Hz); the interval
//! [0, omega_1] adds omega_1 times the integrand at omega_1 (the integrand is flat there). The
//! fraction of the variance in the last decade of the grid is reported (`tail_fraction`) so that
//! a grid that cuts off a resonance can be seen.

use crate::components::wind::turbulence::{TurbulenceModel, temporal_psd};
use crate::error::Error;
use crate::freqresp::{ModalResponse, StateSpace, dense_response};
use faer::c64;

/// A frequency grid: `n` points spaced logarithmically from `start_hz` to `stop_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyGrid {
    /// Lowest frequency (Hz, > 0).
    pub start_hz: f64,
    /// Highest frequency (Hz).
    pub stop_hz: f64,
    /// Number of points (at least 2).
    pub n: usize,
}

impl Default for FrequencyGrid {
    /// 0.01 to 20 Hz, 1 000 points.
    fn default() -> Self {
        Self {
            start_hz: 0.01,
            stop_hz: 20.0,
            n: 1000,
        }
    }
}

impl FrequencyGrid {
    /// The angular frequencies (rad/s), checked.
    pub fn omegas(&self) -> Result<Vec<f64>, Error> {
        if !(self.start_hz > 0.0
            && self.stop_hz > self.start_hz
            && self.stop_hz.is_finite()
            && self.n >= 2)
        {
            return Err(Error::InvalidSetting {
                field: "frequencies".into(),
                message: format!(
                    "expected 0 < start < stop (Hz) and at least 2 points, found {}:{}:{}",
                    self.start_hz, self.stop_hz, self.n
                ),
            });
        }
        let (l0, l1) = (self.start_hz.ln(), self.stop_hz.ln());
        Ok((0..self.n)
            .map(|k| {
                2.0 * std::f64::consts::PI * (l0 + (l1 - l0) * k as f64 / (self.n - 1) as f64).exp()
            })
            .collect())
    }
}

/// What the analysis needs besides the linear model.
#[derive(Debug, Clone)]
pub struct TurbulenceSetup {
    /// The spectrum (von Karman for CS 25.341(b)).
    pub model: TurbulenceModel,
    /// Scale length L (m).
    pub scale_length_m: f64,
    /// The spectrum's component: 2 vertical (w), 1 lateral (v) (both the transverse form).
    pub component: usize,
    /// True airspeed V (m/s) of the operating point.
    pub airspeed: f64,
    /// The frequency grid.
    pub grid: FrequencyGrid,
    /// The disturbance columns of the gust direction: (input column of B/D, delay tau_z in s).
    pub columns: Vec<(usize, f64)>,
    /// The outputs analysed (rows of C/D).
    pub outputs: Vec<usize>,
    /// The limit turbulence intensity U_sigma (m/s TAS).
    pub u_sigma: f64,
}

/// One output's result.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutputResult {
    /// Output index (row of the linear model).
    pub output: usize,
    /// A-bar, N0 and the limit loads.
    #[serde(flatten)]
    pub quantity: Quantity,
}

/// The turbulence quantities of one output.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Quantity {
    /// A-bar: the RMS response per unit RMS gust velocity (output unit per m/s).
    pub a_bar: f64,
    /// Characteristic frequency N0 (Hz).
    pub n0_hz: f64,
    /// The 1 g (trim) value P_1g.
    pub value_1g: f64,
    /// P_1g + U_sigma A-bar.
    pub limit_max: f64,
    /// P_1g - U_sigma A-bar.
    pub limit_min: f64,
    /// Share of the variance in the grid's last decade.
    pub tail_fraction: f64,
}

/// The analysis result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TurbulenceResult {
    /// Per analysed output, in the order asked.
    pub outputs: Vec<OutputResult>,
    /// The frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// The response PSD U_sigma^2 |H_y|^2 Phi per output (output unit^2 per Hz), for plots.
    pub psd: Vec<Vec<f64>>,
    /// How the responses were computed: `modal` or `dense` (fallback), with the modal check.
    pub method: String,
    /// The modal form's relative difference from a dense solve at the check frequency.
    pub modal_check_error: Option<f64>,
    /// U_sigma used (m/s TAS).
    pub u_sigma: f64,
    /// Eigenvalues of A with a positive real part (re, im), when the modal form was used: the
    /// response of an unstable model is not a stationary process, and its A-bar is only that
    /// of its frequency response.
    pub unstable: Vec<(f64, f64)>,
}

/// The frequency-domain turbulence analysis of a linear model `ss` with trim outputs `y0`
/// (module docs).
pub fn analyse(
    ss: &StateSpace,
    y0: &[f64],
    setup: &TurbulenceSetup,
) -> Result<TurbulenceResult, Error> {
    let omegas = setup.grid.omegas()?;
    if !(setup.airspeed > 0.0 && setup.airspeed.is_finite()) {
        return Err(Error::invalid(
            "airspeed",
            format!(
                "the turbulence analysis needs a positive airspeed, found {}",
                setup.airspeed
            ),
        ));
    }
    if !(setup.scale_length_m > 0.0 && setup.scale_length_m.is_finite()) {
        return Err(Error::invalid(
            "scale_length_m",
            format!("expected a positive length, found {}", setup.scale_length_m),
        ));
    }
    if !(setup.u_sigma >= 0.0 && setup.u_sigma.is_finite()) {
        return Err(Error::invalid(
            "u_sigma",
            format!("expected a non-negative intensity, found {}", setup.u_sigma),
        ));
    }
    if setup.columns.is_empty() {
        return Err(Error::invalid(
            "disturbance inputs",
            "the linear model has no gust inputs in this direction",
        ));
    }
    if let Some(&(j, _)) = setup.columns.iter().find(|(j, _)| *j >= ss.m) {
        return Err(Error::invalid(
            "disturbance inputs",
            format!("input column {j} is out of range ({} inputs)", ss.m),
        ));
    }
    if let Some(&i) = setup.outputs.iter().find(|&&i| i >= ss.p || i >= y0.len()) {
        return Err(Error::invalid(
            "outputs",
            format!("output row {i} is out of range ({} outputs)", ss.p),
        ));
    }
    let nf = omegas.len();
    let np = setup.outputs.len();
    // |H_y(omega)|^2 per output and frequency.
    let mut h2 = vec![vec![0.0; nf]; np];
    let check = (omegas[0] * omegas[nf - 1]).sqrt();
    let mut unstable = Vec::new();
    let (method, check_error) = match ModalResponse::new(ss, check) {
        Ok(modal) => {
            unstable = modal
                .eigenvalues()
                .iter()
                .filter(|l| l.re > 1e-9 * l.norm().max(1.0))
                .map(|l| (l.re, l.im))
                .collect();
            let (n, _, p) = modal.dims();
            let mut r = vec![c64::new(0.0, 0.0); n];
            let mut g = vec![c64::new(0.0, 0.0); p];
            let mut h = vec![c64::new(0.0, 0.0); p];
            for (f, &w) in omegas.iter().enumerate() {
                modal.resolvent_into(w, &mut r);
                h.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
                for &(j, tau) in &setup.columns {
                    modal.column_into(j, &r, &mut g);
                    let e = c64::new((w * tau).cos(), -(w * tau).sin());
                    for (hv, gv) in h.iter_mut().zip(&g) {
                        *hv += gv * e;
                    }
                }
                for (k, &i) in setup.outputs.iter().enumerate() {
                    h2[k][f] = h[i].norm_sqr();
                }
            }
            ("modal".to_string(), Some(modal.check_error()))
        }
        Err(_) => {
            for (f, &w) in omegas.iter().enumerate() {
                let g = dense_response(ss, w)?;
                for (k, &i) in setup.outputs.iter().enumerate() {
                    let mut hv = c64::new(0.0, 0.0);
                    for &(j, tau) in &setup.columns {
                        hv += g[i * ss.m + j] * c64::new((w * tau).cos(), -(w * tau).sin());
                    }
                    h2[k][f] = hv.norm_sqr();
                }
            }
            ("dense".to_string(), None)
        }
    };
    let phi: Vec<f64> = omegas
        .iter()
        .map(|&w| {
            temporal_psd(
                setup.model,
                setup.component,
                1.0,
                setup.scale_length_m,
                setup.airspeed,
                w,
            )
        })
        .collect();
    let last_decade = omegas[nf - 1] / 10.0;
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut outputs = Vec::with_capacity(np);
    let mut psd = Vec::with_capacity(np);
    for (k, &i) in setup.outputs.iter().enumerate() {
        let s: Vec<f64> = (0..nf).map(|f| h2[k][f] * phi[f]).collect();
        let (mut m0, mut m2, mut tail) = (omegas[0] * s[0], 0.0, 0.0);
        for f in 1..nf {
            let dw = omegas[f] - omegas[f - 1];
            let a = 0.5 * dw * (s[f] + s[f - 1]);
            m0 += a;
            m2 += 0.5
                * dw
                * (omegas[f] * omegas[f] * s[f] + omegas[f - 1] * omegas[f - 1] * s[f - 1]);
            if omegas[f - 1] >= last_decade {
                tail += a;
            }
        }
        let a_bar = m0.sqrt();
        let n0 = if m0 > 0.0 {
            (m2 / m0).sqrt() / two_pi
        } else {
            0.0
        };
        let y = y0[i];
        outputs.push(OutputResult {
            output: i,
            quantity: Quantity {
                a_bar,
                n0_hz: n0,
                value_1g: y,
                limit_max: y + setup.u_sigma * a_bar,
                limit_min: y - setup.u_sigma * a_bar,
                tail_fraction: if m0 > 0.0 { tail / m0 } else { 0.0 },
            },
        });
        // Per Hz: Phi per rad/s times 2 pi.
        psd.push(
            s.iter()
                .map(|v| v * two_pi * setup.u_sigma * setup.u_sigma)
                .collect(),
        );
    }
    Ok(TurbulenceResult {
        outputs,
        frequencies_hz: omegas.iter().map(|w| w / two_pi).collect(),
        psd,
        method,
        modal_check_error: check_error,
        u_sigma: setup.u_sigma,
        unstable,
    })
}

/// The turbulence intensity of a job.
#[derive(Debug, Clone, PartialEq)]
pub enum Intensity {
    /// CS 25.341(b): U_sigma = U_sigma,ref(h) F_g, halved at V_D. With the aircraft data
    /// (`Some`), F_g and the V_C-V_D factor as for the discrete gust; without (`None`),
    /// F_g = 1 and the V_C value (the conservative end of both).
    Cs25(Option<crate::sim::scenario::Cs25Spec>),
    /// A given U_sigma (m/s TAS).
    Given(f64),
}

/// A continuous-turbulence analysis at one flight condition (`flexair turbulence`).
#[derive(Debug, Clone)]
pub struct TurbulenceJob {
    /// Lateral (v) turbulence instead of vertical (w).
    pub lateral: bool,
    /// Frequency grid.
    pub grid: FrequencyGrid,
    /// Spectrum. Default von Karman.
    pub spectrum: TurbulenceModel,
    /// Scale length (m). Default 762 (CS 25.341(b)).
    pub scale_length_m: f64,
    /// U_sigma.
    pub intensity: Intensity,
}

impl Default for TurbulenceJob {
    fn default() -> Self {
        Self {
            lateral: false,
            grid: FrequencyGrid::default(),
            spectrum: TurbulenceModel::VonKarman,
            scale_length_m: crate::components::wind::cs25::TURBULENCE_SCALE_M,
            intensity: Intensity::Cs25(None),
        }
    }
}

/// The result of a job.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TurbulenceJobResult {
    /// Station -> component -> quantity.
    pub stations: std::collections::BTreeMap<String, std::collections::BTreeMap<String, Quantity>>,
    /// The load factor nz.
    pub nz: Quantity,
    /// U_sigma used (m/s TAS).
    pub u_sigma_m_s: f64,
    /// True airspeed (m/s) and altitude (m) of the trim.
    pub airspeed_m_s: f64,
    /// Geometric altitude (m).
    pub altitude_m: f64,
    /// `vertical` or `lateral`.
    pub direction: String,
    /// `modal` or `dense`.
    pub method: String,
    /// The modal form's check against a dense solve.
    pub modal_check_error: Option<f64>,
    /// The disturbance inputs used: (name, delay in s).
    pub inputs: Vec<(String, f64)>,
    /// Warnings (an unstable linear model).
    pub warnings: Vec<String>,
    /// The frequencies (Hz) of the PSDs.
    #[serde(skip)]
    pub frequencies_hz: Vec<f64>,
    /// (name, unit, response PSD (unit^2/Hz)) of every quantity, nz last.
    #[serde(skip)]
    pub psd: Vec<(String, String, Vec<f64>)>,
}

/// The CS 25.341(b) U_sigma (m/s TAS) at geometric altitude `h` (m), density `rho` and true
/// airspeed `v` (module docs of [`crate::components::wind::cs25`]).
pub fn cs25_intensity(
    spec: Option<&crate::sim::scenario::Cs25Spec>,
    h: f64,
    rho: f64,
    v: f64,
) -> f64 {
    let (fg, speed) = spec.map_or((1.0, 1.0), |c| {
        crate::sim::environment::cs25_factors(c, h, v * (rho / crate::atmosphere::RHO0).sqrt())
    });
    crate::components::wind::cs25::turbulence_intensity(h, fg, speed)
}

/// The disturbance inputs of `lin` for the gust direction (vertical `gust_w.ZONE`, lateral
/// `gust_v.ZONE`): (column of B_w / D_w, delay tau_z (s), name).
pub fn gust_columns(
    lin: &crate::linearize::LinearModel,
    lateral: bool,
) -> Vec<(usize, f64, String)> {
    let axis = if lateral { 1 } else { 2 };
    lin.layout
        .disturbances
        .iter()
        .enumerate()
        .filter_map(|(j, r)| match r {
            crate::model::DisturbanceRole::Gust { axis: a, .. } if *a == axis => Some((
                j,
                lin.disturbance_delay_s[j],
                lin.disturbances.signals[j].name.clone(),
            )),
            _ => None,
        })
        .collect()
}

/// B_w, D_w and their number of columns.
fn disturbance_matrices(lin: &crate::linearize::LinearModel) -> (&[f64], &[f64], usize) {
    (&lin.b_w, &lin.d_w, lin.n_w())
}

/// Trim `model` for `targets` in the steady part of `env`, linearize, and analyse the
/// continuous turbulence of `job` for every station component and nz: the analysis of
/// `flexair turbulence` and `Aircraft.turbulence` (both faces call this one function).
pub fn trim_and_run(
    model: &std::sync::Arc<crate::model::Model>,
    env: &crate::sim::scenario::EnvironmentSpec,
    targets: &crate::run::TrimTargets,
    job: &TurbulenceJob,
) -> Result<TurbulenceJobResult, Error> {
    use crate::model::out;
    if let Intensity::Given(u) = job.intensity
        && !(u.is_finite() && u >= 0.0)
    {
        return Err(Error::InvalidSetting {
            field: "u_sigma_m_s".into(),
            message: format!("expected a non-negative turbulence intensity (m/s), found {u}"),
        });
    }
    if let Intensity::Cs25(Some(c)) = &job.intensity
        && let Some((path, message)) = crate::sim::environment::check_cs25(c, "cs25.")
            .into_iter()
            .next()
    {
        return Err(Error::InvalidSetting {
            field: path,
            message,
        });
    }
    job.grid.omegas()?;
    let steady = crate::sim::environment::steady(env)?;
    let op = crate::run::trim_in(model, targets, &steady)?;
    let mut eval = crate::dynamics::Evaluator::new(std::sync::Arc::clone(model));
    eval.env = steady.steady();
    let lin = crate::linearize::linearize(&mut eval, &op.x, &op.u)?;
    let cols = gust_columns(&lin, job.lateral);
    let channels = crate::gust_family::station_channels(model);
    let mut outputs: Vec<usize> = channels.iter().map(|c| c.output).collect();
    outputs.push(out::NZ);
    let v = op.y[out::AIRSPEED];
    let h = op.y[out::ALTITUDE];
    let rho = steady.atmosphere.at_geometric(h).density;
    let u_sigma = match &job.intensity {
        Intensity::Given(u) => *u,
        Intensity::Cs25(c) => cs25_intensity(c.as_ref(), h, rho, v),
    };
    let (bw, dw, m) = disturbance_matrices(&lin);
    let ss = StateSpace {
        n: lin.n(),
        m,
        p: lin.p(),
        a: &lin.a,
        b: bw,
        c: &lin.c,
        d: dw,
    };
    let setup = TurbulenceSetup {
        model: job.spectrum,
        scale_length_m: job.scale_length_m,
        component: if job.lateral { 1 } else { 2 },
        airspeed: v,
        grid: job.grid,
        columns: cols.iter().map(|(j, t, _)| (*j, *t)).collect(),
        outputs: outputs.clone(),
        u_sigma,
    };
    let r = analyse(&ss, &op.y, &setup)?;
    let mut warnings = Vec::new();
    if !r.unstable.is_empty() {
        let roots: Vec<String> = r
            .unstable
            .iter()
            .filter(|(_, im)| *im >= 0.0)
            .map(|(re, im)| {
                format!(
                    "{re:.4} {} {:.4}i 1/s",
                    if *im < 0.0 { '-' } else { '+' },
                    im.abs()
                )
            })
            .collect();
        warnings.push(format!(
            "the linear model at the trim is unstable ({}): the response to turbulence is not stationary and A-bar is only that of the frequency response; close the loop (control laws) or check the aircraft",
            roots.join(", ")
        ));
    }
    let mut stations: std::collections::BTreeMap<
        String,
        std::collections::BTreeMap<String, Quantity>,
    > = Default::default();
    for (c, o) in channels.iter().zip(&r.outputs) {
        stations
            .entry(c.station.clone())
            .or_default()
            .insert(c.component.clone(), o.quantity.clone());
    }
    let psd = channels
        .iter()
        .map(|c| {
            (
                format!("{}.{}", c.station, c.component),
                model.outputs.signals[c.output].unit.clone(),
            )
        })
        .chain(std::iter::once(("nz".to_string(), "-".to_string())))
        .zip(r.psd)
        .map(|((n, u), p)| (n, u, p))
        .collect();
    Ok(TurbulenceJobResult {
        stations,
        nz: r.outputs[outputs.len() - 1].quantity.clone(),
        u_sigma_m_s: u_sigma,
        airspeed_m_s: v,
        altitude_m: h,
        direction: if job.lateral { "lateral" } else { "vertical" }.into(),
        method: r.method,
        modal_check_error: r.modal_check_error,
        inputs: cols.into_iter().map(|(_, t, n)| (n, t)).collect(),
        warnings,
        frequencies_hz: r.frequencies_hz,
        psd,
    })
}

/// The JSON of a result (the `flexair turbulence --json` document and the Python dict).
pub fn to_json(r: &TurbulenceJobResult) -> serde_json::Value {
    serde_json::to_value(r).unwrap_or(serde_json::Value::Null)
}

/// The response PSDs as an SVG figure (log10 of the PSD over frequency), one panel per station
/// and one for nz.
pub fn psd_plot(r: &TurbulenceJobResult, title: &str) -> String {
    use crate::plot::{Chart, Series, figure};
    let mut groups: Vec<(String, Vec<Series>)> = Vec::new();
    for (name, unit, p) in &r.psd {
        let station = name
            .rsplit_once('.')
            .map_or(name.as_str(), |(s, _)| s)
            .to_string();
        let series = Series {
            name: format!("{name} ({unit}^2/Hz)"),
            points: r
                .frequencies_hz
                .iter()
                .zip(p)
                .map(|(f, v)| (*f, if *v > 0.0 { v.log10() } else { f64::NAN }))
                .collect(),
            dots: false,
            line: true,
            start: false,
        };
        match groups.iter_mut().find(|(s, _)| *s == station) {
            Some((_, v)) => v.push(series),
            None => groups.push((station, vec![series])),
        }
    }
    let charts: Vec<Chart> = groups
        .into_iter()
        .map(|(station, series)| Chart {
            title: format!(
                "{title}: response PSD, {station} (U_sigma = {:.2} m/s)",
                r.u_sigma_m_s
            ),
            x_label: "frequency (Hz)".into(),
            y_label: "log10 PSD (unit^2/Hz)".into(),
            series,
            ..Chart::default()
        })
        .collect();
    figure(&charts)
}
