//! Discrete-gust families (`flexair gust`; docs/load-cases.md, *Discrete gusts*).
//!
//! From a trim, one simulation per gust gradient H and sign (up and down, or right and left for
//! lateral gusts): a 1 - cosine gust U(s) = U_ds / 2 (1 - cos(pi s / H)), 0 <= s <= 2 H, started
//! at `start_s` and flown through at the trim's true airspeed (the gust of
//! [`crate::sim::environment`], `kind = "one_minus_cosine"`), its amplitude given or the CS-25
//! design gust velocity U_ds = U_ref F_g (H / 107)^(1/6) ([`crate::components::wind::cs25`]).
//! Every step the tracked channels (the station loads, and the load factor nz) are sampled and
//! their extremes kept with their times; at the time of each extreme the other components of
//! the same station are recorded (the correlated loads). Cases run on `threads` worker threads
//! (each with its own evaluator and integrator); the results are in the order of the cases
//! (gradients ascending, up before down) and do not depend on the number of threads.

use crate::dynamics::Evaluator;
use crate::error::Error;
use crate::integrate::SolverSettings;
use crate::model::Model;
use crate::model::out;
use crate::sim::environment as senv;
use crate::sim::scenario::{Cs25Spec, EnvironmentSpec, GustDesign, GustKind, GustSpec};
use crate::sim::{Schedule, Simulator};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How large the gusts are.
#[derive(Debug, Clone, PartialEq)]
pub enum GustAmplitude {
    /// The CS 25.341(a) design gust velocity with the aircraft's data.
    Cs25(Cs25Spec),
    /// A given peak velocity (m/s TAS) for every gradient.
    Given(f64),
}

/// The gust direction of a family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FamilyDirection {
    /// Vertical: up (+) and down (-).
    Vertical,
    /// Lateral: from the right... towards +y body (+) and the opposite (-).
    Lateral,
}

/// A family of 1 - cosine gusts (module docs).
#[derive(Debug, Clone)]
pub struct GustFamily {
    /// Gust gradients H (m), at least one.
    pub gradients_m: Vec<f64>,
    /// Amplitude rule.
    pub amplitude: GustAmplitude,
    /// Direction.
    pub direction: FamilyDirection,
    /// Simulated time per case (s). Default 10.
    pub duration_s: f64,
    /// Step (s). Default 1e-3.
    pub dt_s: f64,
    /// Solver (`rk4` by default).
    pub solver: String,
    /// Solver settings.
    pub settings: SolverSettings,
    /// Gust start time (s). Default 0.
    pub start_s: f64,
    /// Worker threads (0: the machine's available parallelism).
    pub threads: usize,
    /// Keep every k-th sample of the tracked channels as a time history (0: none).
    pub history_every: usize,
}

impl GustFamily {
    /// A CS-25 family over `gradients_m` with the defaults (10 s at 1 ms, RK4, vertical).
    pub fn new(gradients_m: Vec<f64>, amplitude: GustAmplitude) -> Self {
        Self {
            gradients_m,
            amplitude,
            direction: FamilyDirection::Vertical,
            duration_s: 10.0,
            dt_s: 1e-3,
            solver: "rk4".into(),
            settings: SolverSettings::default(),
            start_s: 0.0,
            threads: 0,
            history_every: 0,
        }
    }

    /// `n` gradients evenly spaced from `start` to `stop` (m).
    pub fn gradients(start: f64, stop: f64, n: usize) -> Vec<f64> {
        match n {
            0 => Vec::new(),
            1 => vec![start],
            _ => (0..n)
                .map(|k| start + (stop - start) * k as f64 / (n - 1) as f64)
                .collect(),
        }
    }
}

/// A tracked quantity: component `component` of station `station`, output `output`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Station name (the group of the correlated loads).
    pub station: String,
    /// Component name (`fx` .. `mz`).
    pub component: String,
    /// Output index.
    pub output: usize,
}

/// The extremes of one channel in one case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Extremes {
    /// Largest value.
    pub max: f64,
    /// Smallest value.
    pub min: f64,
    /// Time of the largest (s).
    pub t_max: f64,
    /// Time of the smallest (s).
    pub t_min: f64,
    /// The station's components at `t_max` (component -> value).
    pub correlated_max: BTreeMap<String, f64>,
    /// The station's components at `t_min`.
    pub correlated_min: BTreeMap<String, f64>,
}

/// One gust of the family and its peaks.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GustCase {
    /// Gradient H (m).
    pub gradient_m: f64,
    /// `up`/`down` (vertical) or `right`/`left` (lateral).
    pub sense: String,
    /// Signed peak gust velocity (m/s TAS): + up or right.
    pub amplitude_m_s: f64,
    /// Load factor extremes.
    pub nz: Extremes,
    /// Station -> component -> extremes.
    pub stations: BTreeMap<String, BTreeMap<String, Extremes>>,
    /// Sampled time histories (time, then one series per channel in channel order) when asked.
    #[serde(skip)]
    pub history: Option<(Vec<f64>, Vec<Vec<f64>>)>,
}

/// The envelope over the family of one channel.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Envelope {
    /// Largest value over all cases.
    pub max: f64,
    /// Smallest value over all cases.
    pub min: f64,
    /// Its time in its case (s).
    pub t_max: f64,
    /// Its time in its case (s).
    pub t_min: f64,
    /// The gradient of the case with the largest value (m).
    pub gradient_m_max: f64,
    /// The gradient of the case with the smallest value (m).
    pub gradient_m_min: f64,
    /// The sense of that case.
    pub sense_max: String,
    /// The sense of that case.
    pub sense_min: String,
    /// The station's components at the maximum.
    pub correlated_max: BTreeMap<String, f64>,
    /// The station's components at the minimum.
    pub correlated_min: BTreeMap<String, f64>,
}

/// The result of a family.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GustFamilyResult {
    /// Station -> component -> envelope.
    pub stations: BTreeMap<String, BTreeMap<String, Envelope>>,
    /// Load factor envelope.
    pub nz: Envelope,
    /// Every case, gradients ascending, up (right) before down (left).
    pub cases: Vec<GustCase>,
    /// The channels in the order of the histories.
    #[serde(skip)]
    pub channels: Vec<Channel>,
}

/// The gust specification of one case.
fn case_spec(family: &GustFamily, gradient: f64, up: bool, airspeed: f64) -> GustSpec {
    let angle = match (family.direction, up) {
        (FamilyDirection::Vertical, true) => 0.0,
        (FamilyDirection::Vertical, false) => 180.0,
        (FamilyDirection::Lateral, true) => 90.0,
        (FamilyDirection::Lateral, false) => -90.0,
    };
    let (amplitude_m_s, design, cs25) = match &family.amplitude {
        GustAmplitude::Given(a) => (Some(*a), None, None),
        GustAmplitude::Cs25(c) => (None, Some(GustDesign::Cs25), Some(c.clone())),
    };
    GustSpec {
        kind: GustKind::OneMinusCosine,
        start_s: Some(family.start_s),
        start_m: None,
        direction: None,
        angle_deg: Some(angle),
        direction_n: None,
        heading_deg: None,
        amplitude_m_s,
        design,
        cs25,
        gradient_m: Some(gradient),
        length_m: None,
        duration_s: None,
        time_s: None,
        distance_m: None,
        values_m_s: None,
        airspeed_m_s: Some(airspeed),
        altitude_m: None,
    }
}

/// Check a family's settings (errors name the setting).
fn check(family: &GustFamily) -> Result<(), Error> {
    let bad = |field: &str, message: String| {
        Err(Error::InvalidSetting {
            field: field.into(),
            message,
        })
    };
    if family.gradients_m.is_empty() {
        return bad("gradients", "expected at least one gust gradient".into());
    }
    if let Some(h) = family
        .gradients_m
        .iter()
        .find(|h| !(h.is_finite() && **h > 0.0))
    {
        return bad(
            "gradients",
            format!("expected positive gust gradients (m), found {h}"),
        );
    }
    // Every case's gust through the scenario checks (H range under CS-25, the aircraft data):
    // the problems name the gust's fields (`gradient_m`, `cs25.mlw_kg`, ...).
    let mut problems: Vec<(String, String)> = Vec::new();
    for &h in &family.gradients_m {
        let spec = EnvironmentSpec {
            gusts: vec![case_spec(family, h, true, 1.0)],
            ..EnvironmentSpec::default()
        };
        for (path, message) in senv::check(&spec, "") {
            let path = path.trim_start_matches("gusts[0].").to_string();
            if !problems.iter().any(|(p, m)| *p == path && *m == message) {
                problems.push((path, message));
            }
        }
    }
    if let Some((path, message)) = problems.into_iter().next() {
        return bad(&path, message);
    }
    if let GustAmplitude::Given(a) = family.amplitude
        && !a.is_finite()
    {
        return bad(
            "amplitude",
            format!("expected a finite velocity, found {a}"),
        );
    }
    if !(family.duration_s.is_finite() && family.duration_s > 0.0) {
        return bad(
            "duration",
            format!("expected a positive duration, found {}", family.duration_s),
        );
    }
    if !(family.dt_s.is_finite() && family.dt_s > 0.0 && family.dt_s <= family.duration_s) {
        return bad(
            "dt",
            format!(
                "expected a positive step no longer than the duration, found {}",
                family.dt_s
            ),
        );
    }
    if !(family.start_s.is_finite() && family.start_s >= 0.0) {
        return bad(
            "start",
            format!(
                "expected a non-negative start time, found {}",
                family.start_s
            ),
        );
    }
    Ok(())
}

/// Running extremes of one channel: (max, min, t_max, t_min) and the station's values at each.
struct Running {
    max: f64,
    min: f64,
    t_max: f64,
    t_min: f64,
    at_max: Vec<f64>,
    at_min: Vec<f64>,
}

/// Finished cases of one worker, by index.
type Done = Vec<(usize, Result<GustCase, Error>)>;

struct Tracker<'a> {
    channels: &'a [Channel],
    /// For each channel: indices (into `channels`) of its station's channels.
    groups: Vec<Vec<usize>>,
    nz: usize,
    ext: Vec<Running>,
    nz_ext: (f64, f64, f64, f64),
    every: usize,
    k: usize,
    t_hist: Vec<f64>,
    hist: Vec<Vec<f64>>,
}

impl<'a> Tracker<'a> {
    fn new(channels: &'a [Channel], nz: usize, every: usize) -> Self {
        let groups = channels
            .iter()
            .map(|c| {
                channels
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| o.station == c.station)
                    .map(|(i, _)| i)
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>();
        let ext = groups
            .iter()
            .map(|g| Running {
                max: f64::NEG_INFINITY,
                min: f64::INFINITY,
                t_max: 0.0,
                t_min: 0.0,
                at_max: vec![0.0; g.len()],
                at_min: vec![0.0; g.len()],
            })
            .collect();
        Self {
            channels,
            groups,
            nz,
            ext,
            nz_ext: (f64::NEG_INFINITY, f64::INFINITY, 0.0, 0.0),
            every,
            k: 0,
            t_hist: Vec::new(),
            hist: vec![Vec::new(); channels.len() + 1],
        }
    }

    fn observe(&mut self, t: f64, y: &[f64]) {
        for (c, ch) in self.channels.iter().enumerate() {
            let v = y[ch.output];
            let e = &mut self.ext[c];
            if v > e.max {
                e.max = v;
                e.t_max = t;
                for (slot, &j) in e.at_max.iter_mut().zip(&self.groups[c]) {
                    *slot = y[self.channels[j].output];
                }
            }
            if v < e.min {
                e.min = v;
                e.t_min = t;
                for (slot, &j) in e.at_min.iter_mut().zip(&self.groups[c]) {
                    *slot = y[self.channels[j].output];
                }
            }
        }
        let v = y[self.nz];
        if v > self.nz_ext.0 {
            self.nz_ext.0 = v;
            self.nz_ext.2 = t;
        }
        if v < self.nz_ext.1 {
            self.nz_ext.1 = v;
            self.nz_ext.3 = t;
        }
        if self.every > 0 {
            if self.k.is_multiple_of(self.every) {
                self.t_hist.push(t);
                for (c, ch) in self.channels.iter().enumerate() {
                    self.hist[c].push(y[ch.output]);
                }
                self.hist[self.channels.len()].push(v);
            }
            self.k += 1;
        }
    }

    fn finish(self, gradient_m: f64, sense: &str, amplitude_m_s: f64) -> GustCase {
        let mut stations: BTreeMap<String, BTreeMap<String, Extremes>> = BTreeMap::new();
        for (c, ch) in self.channels.iter().enumerate() {
            let e = &self.ext[c];
            let corr = |vals: &[f64]| {
                self.groups[c]
                    .iter()
                    .zip(vals)
                    .map(|(&j, &v)| (self.channels[j].component.clone(), v))
                    .collect::<BTreeMap<_, _>>()
            };
            stations.entry(ch.station.clone()).or_default().insert(
                ch.component.clone(),
                Extremes {
                    max: e.max,
                    min: e.min,
                    t_max: e.t_max,
                    t_min: e.t_min,
                    correlated_max: corr(&e.at_max),
                    correlated_min: corr(&e.at_min),
                },
            );
        }
        GustCase {
            gradient_m,
            sense: sense.into(),
            amplitude_m_s,
            nz: Extremes {
                max: self.nz_ext.0,
                min: self.nz_ext.1,
                t_max: self.nz_ext.2,
                t_min: self.nz_ext.3,
                correlated_max: BTreeMap::new(),
                correlated_min: BTreeMap::new(),
            },
            stations,
            history: (self.every > 0).then_some((self.t_hist, self.hist)),
        }
    }
}

/// Run one case.
fn run_case(
    model: &Arc<Model>,
    env: &EnvironmentSpec,
    start_point: (&[f64], &[f64]),
    family: &GustFamily,
    channels: &[Channel],
    gradient: f64,
    up: bool,
) -> Result<GustCase, Error> {
    let (x0, u0) = start_point;
    let steady = senv::steady(env)?;
    let start = senv::Start::of_state(model, &steady.wind_n, x0);
    let mut spec = env.clone();
    spec.gusts.clear();
    spec.turbulence = None;
    let g = case_spec(family, gradient, up, start.airspeed);
    let amplitude = match &family.amplitude {
        GustAmplitude::Given(a) => *a,
        GustAmplitude::Cs25(_) => {
            senv::design_amplitude(&g, &start, &steady.atmosphere).unwrap_or(0.0)
        }
    };
    spec.gusts.push(g);
    let mut eval = Evaluator::new(Arc::clone(model));
    eval.env = senv::build(&spec, &start)?;
    let mut sim = Simulator::new(
        eval,
        x0.to_vec(),
        family.dt_s,
        &family.solver,
        &family.settings,
    )?;
    let mut tracker = Tracker::new(channels, out::NZ, family.history_every);
    crate::sim::run(
        &mut sim,
        family.duration_s,
        u0,
        &Schedule::default(),
        1,
        &mut |s| {
            tracker.observe(s.t, s.y);
            Ok(())
        },
    )?;
    let sense = match (family.direction, up) {
        (FamilyDirection::Vertical, true) => "up",
        (FamilyDirection::Vertical, false) => "down",
        (FamilyDirection::Lateral, true) => "right",
        (FamilyDirection::Lateral, false) => "left",
    };
    Ok(tracker.finish(gradient, sense, if up { amplitude } else { -amplitude }))
}

fn envelope<'a>(cases: impl Iterator<Item = (&'a GustCase, &'a Extremes)>) -> Envelope {
    let mut e = Envelope {
        max: f64::NEG_INFINITY,
        min: f64::INFINITY,
        t_max: 0.0,
        t_min: 0.0,
        gradient_m_max: 0.0,
        gradient_m_min: 0.0,
        sense_max: String::new(),
        sense_min: String::new(),
        correlated_max: BTreeMap::new(),
        correlated_min: BTreeMap::new(),
    };
    for (c, x) in cases {
        if x.max > e.max {
            e.max = x.max;
            e.t_max = x.t_max;
            e.gradient_m_max = c.gradient_m;
            e.sense_max = c.sense.clone();
            e.correlated_max = x.correlated_max.clone();
        }
        if x.min < e.min {
            e.min = x.min;
            e.t_min = x.t_min;
            e.gradient_m_min = c.gradient_m;
            e.sense_min = c.sense.clone();
            e.correlated_min = x.correlated_min.clone();
        }
    }
    e
}

/// Run the family from the state `x0` with the inputs `u0` held (a trim in the steady part of
/// `env`, [`crate::trim::OperatingPoint`]), tracking `channels` and nz (module docs).
pub fn run_family(
    model: &Arc<Model>,
    env: &EnvironmentSpec,
    x0: &[f64],
    u0: &[f64],
    family: &GustFamily,
    channels: &[Channel],
) -> Result<GustFamilyResult, Error> {
    check(family)?;
    if let Some(c) = channels.iter().find(|c| c.output >= model.n_outputs()) {
        return Err(Error::invalid(
            "channels",
            format!(
                "output {} of `{}.{}` is out of range",
                c.output, c.station, c.component
            ),
        ));
    }
    let jobs: Vec<(f64, bool)> = family
        .gradients_m
        .iter()
        .flat_map(|&h| [(h, true), (h, false)])
        .collect();
    let threads = match family.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    }
    .min(jobs.len())
    .max(1);
    let next = AtomicUsize::new(0);
    let mut slots: Vec<Option<Result<GustCase, Error>>> = (0..jobs.len()).map(|_| None).collect();
    let done: Result<Done, Error> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= jobs.len() {
                            break;
                        }
                        let (h, up) = jobs[k];
                        let r = run_case(model, env, (x0, u0), family, channels, h, up);
                        let failed = r.is_err();
                        done.push((k, r));
                        if failed {
                            // Stop handing out work: the family fails with the first error.
                            next.store(jobs.len(), Ordering::Relaxed);
                        }
                    }
                    done
                })
            })
            .collect();
        let mut all = Vec::new();
        for h in handles {
            all.extend(
                h.join()
                    .map_err(|_| Error::invalid("gust family", "a worker thread panicked"))?,
            );
        }
        Ok(all)
    });
    for (k, r) in done? {
        slots[k] = Some(r);
    }
    let mut cases = Vec::with_capacity(jobs.len());
    for (k, s) in slots.into_iter().enumerate() {
        match s {
            Some(Ok(c)) => cases.push(c),
            Some(Err(e)) => {
                let (h, up) = jobs[k];
                return Err(Error::invalid(
                    "gust family",
                    format!(
                        "the gust of gradient {h} m ({}) failed: {e}",
                        if up { "up/right" } else { "down/left" }
                    ),
                ));
            }
            // Not run because another case failed first: that error is reported above.
            None => {}
        }
    }
    let mut stations: BTreeMap<String, BTreeMap<String, Envelope>> = BTreeMap::new();
    for ch in channels {
        let env = envelope(
            cases
                .iter()
                .map(|c| (c, &c.stations[&ch.station][&ch.component])),
        );
        stations
            .entry(ch.station.clone())
            .or_default()
            .insert(ch.component.clone(), env);
    }
    let nz = envelope(cases.iter().map(|c| (c, &c.nz)));
    Ok(GustFamilyResult {
        stations,
        nz,
        cases,
        channels: channels.to_vec(),
    })
}

/// The tracked channels of `model`: every component of every monitoring station, in the
/// model's output order.
pub fn station_channels(model: &Model) -> Vec<Channel> {
    const COMPONENTS: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];
    model
        .layout
        .outputs
        .iter()
        .enumerate()
        .filter_map(|(i, role)| match role {
            crate::model::OutputRole::Station { station, component } => Some(Channel {
                station: model.stations.stations[*station].name.clone(),
                component: COMPONENTS[*component].to_string(),
                output: i,
            }),
            _ => None,
        })
        .collect()
}

/// The JSON of a result (the `flexair gust --json` document and the Python dict): `stations`,
/// `nz`, `cases` (module docs).
pub fn to_json(r: &GustFamilyResult) -> serde_json::Value {
    serde_json::to_value(r).unwrap_or(serde_json::Value::Null)
}

/// SVG plots of a family (time histories and correlated loads).
pub mod plots {
    use super::GustFamilyResult;
    use crate::plot::{Chart, Marker, Series, figure};

    fn series_of(r: &GustFamilyResult, channel: usize) -> Vec<Series> {
        r.cases
            .iter()
            .filter_map(|c| {
                let (t, h) = c.history.as_ref()?;
                Some(Series {
                    name: format!("H {} m {}", c.gradient_m, c.sense),
                    points: t.iter().copied().zip(h[channel].iter().copied()).collect(),
                    dots: false,
                    line: true,
                    start: false,
                })
            })
            .collect()
    }

    /// The load factor of every case over time.
    pub fn nz(r: &GustFamilyResult, title: &str) -> String {
        figure(&[Chart {
            title: format!("{title}: load factor in the gusts"),
            x_label: "time (s)".into(),
            y_label: "nz (-)".into(),
            series: series_of(r, r.channels.len()),
            ..Chart::default()
        }])
    }

    /// One panel per component of `station`: its value over time in every case.
    pub fn histories(r: &GustFamilyResult, station: &str, title: &str) -> String {
        let charts: Vec<Chart> = r
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.station == station)
            .map(|(i, c)| Chart {
                title: format!("{title}: {station}.{}", c.component),
                x_label: "time (s)".into(),
                y_label: format!("{} ({})", c.component, unit_of(&c.component)),
                series: series_of(r, i),
                ..Chart::default()
            })
            .collect();
        figure(&charts)
    }

    fn unit_of(component: &str) -> &'static str {
        if component.starts_with('f') {
            "N"
        } else {
            "N m"
        }
    }

    /// Correlated loads: for the pairs (mx, my), (fz, mx) and (fy, mz) of `station` that
    /// exist, the trajectories of every case in the plane of the pair, with the envelope's
    /// extremes of each component marked.
    pub fn potato(r: &GustFamilyResult, station: &str, title: &str) -> String {
        let index = |comp: &str| {
            r.channels
                .iter()
                .position(|c| c.station == station && c.component == comp)
        };
        let mut charts = Vec::new();
        for (a, b) in [("mx", "my"), ("fz", "mx"), ("fy", "mz")] {
            let (Some(ia), Some(ib)) = (index(a), index(b)) else {
                continue;
            };
            let series = r
                .cases
                .iter()
                .filter_map(|c| {
                    let (_, h) = c.history.as_ref()?;
                    Some(Series {
                        name: format!("H {} m {}", c.gradient_m, c.sense),
                        points: h[ia].iter().copied().zip(h[ib].iter().copied()).collect(),
                        dots: false,
                        line: true,
                        start: false,
                    })
                })
                .collect();
            let mut markers = Vec::new();
            if let Some(comps) = r.stations.get(station) {
                for (comp, e) in comps {
                    if comp != a && comp != b {
                        continue;
                    }
                    for (label, corr) in [("max", &e.correlated_max), ("min", &e.correlated_min)] {
                        if let (Some(&x), Some(&y)) = (corr.get(a), corr.get(b)) {
                            markers.push(Marker {
                                x,
                                y,
                                label: format!("{comp} {label}"),
                            });
                        }
                    }
                }
            }
            charts.push(Chart {
                title: format!("{title}: {station} correlated loads {a} - {b}"),
                x_label: format!("{a} ({})", unit_of(a)),
                y_label: format!("{b} ({})", unit_of(b)),
                series,
                markers,
                ..Chart::default()
            });
        }
        figure(&charts)
    }
}

/// Trim `model` for `targets` in the steady part of `env`, then run `family` from the trim
/// with the station channels: the analysis of `flexair gust` and `Aircraft.gust` (both faces
/// call this one function).
pub fn trim_and_run(
    model: &Arc<Model>,
    env: &EnvironmentSpec,
    targets: &crate::run::TrimTargets,
    family: &GustFamily,
) -> Result<GustFamilyResult, Error> {
    check(family)?;
    let steady = senv::steady(env)?;
    let op = crate::run::trim_in(model, targets, &steady)?;
    run_family(model, env, &op.x, &op.u, family, &station_channels(model))
}

/// A gust specification with every optional field empty (to fill with struct update syntax).
pub fn empty_gust() -> GustSpec {
    GustSpec {
        kind: GustKind::OneMinusCosine,
        start_s: None,
        start_m: None,
        direction: None,
        angle_deg: None,
        direction_n: None,
        heading_deg: None,
        amplitude_m_s: None,
        design: None,
        cs25: None,
        gradient_m: None,
        length_m: None,
        duration_s: None,
        time_s: None,
        distance_m: None,
        values_m_s: None,
        airspeed_m_s: None,
        altitude_m: None,
    }
}
