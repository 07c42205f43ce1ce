//! Flutter and aeroservoelastic stability (docs/physics.md, *Flutter and aeroservoelastic
//! stability*; `docs/flutter.md`).
//!
//! **State-space sweep.** At every value of the sweep parameter (true airspeed at a fixed
//! altitude, or the gain of one control law at a fixed airspeed) the model is linearized
//! ([`crate::linearize::linearize`], Euler coordinates) and the eigenvalues and right
//! eigenvectors of the analysed part of A are computed:
//!
//! - *free-free*: the model is trimmed straight and level at that speed and altitude
//!   ([`crate::trim::trim`], warm-started from the previous point) and the whole A is analysed,
//!   except the kinematic states x_n, y_n and psi, whose columns are zero outside their own rows
//!   (nothing depends on them in still air), so that A is block triangular and their zero
//!   eigenvalues are exact and carry no information;
//! - *clamped*: the rigid-body states (x_n, y_n, z_n, phi, theta, psi, u, v, w, p, q, r) are
//!   held: their rows and columns are removed from A, leaving the elastic, actuator, engine,
//!   control-law and aerodynamic-lag system. There is no trim: the flight condition is the
//!   *level state* at that speed: the file's initial attitude, angle of attack, sideslip and
//!   controls, zero body rates, undeformed structure (eta = 0), airspeed from the sweep and the
//!   altitude of the analysis, with actuators, engines, control laws and lag states at their
//!   equilibrium ([`crate::dynamics::Evaluator::set_equilibrium`]). The clamped A depends on
//!   the flight condition only through qbar, V and Mach.
//!
//! **Tracking** ([`track`]): eigenvalues are followed from point to point by eigenvector
//! correlation (MAC plus a relative eigenvalue distance, greedy on the nearest candidates and
//! the Hungarian method for the rest), so crossing frequencies keep their labels. All n
//! eigenvalues are tracked; a track is reported if its eigenvalue has Im >= 0 at the first point
//! (one per complex pair) or becomes real somewhere (both roots of a pair that splits on the
//! real axis). Labels are the modal classification at the first point
//! ([`crate::linearize::modal_analysis`], e.g. `elastic: sym_wing_bending_1`, `short period`),
//! refined for aerodynamic-lag roots (`lag: lag2.pitch`, the dominant lag state) and
//! control-law roots (`control law: NAME`); repeated labels get a suffix ` (2)`.
//!
//! **Onset.** A track *grows* where Re > 1e-9 max(|lambda|, 1e-3). The first interval of the
//! sweep where a reported track goes from not growing to growing brackets an instability:
//! *flutter* if the root is complex at the upper end, *divergence* if it is real. Tracks that
//! grow at the first point are reported as unstable from the start and not searched; kinematic
//! and height roots are not searched. The bracket is bisected (the track is followed into the
//! midpoint by its eigenvector) until (hi - lo) <= `tolerance` max(|lo|, |hi|) (default 1e-4),
//! and the onset is the zero of Re interpolated linearly inside the final bracket. The headline
//! flutter and divergence points ([`FlutterResult::flutter`], [`FlutterResult::divergence`])
//! are the lowest onsets of tracks that are not rigid-body flight-mechanics modes (phugoid,
//! spiral, Dutch roll, roll, height, kinematic; the short period is kept because it takes part
//! in body-freedom flutter); all onsets are listed in [`FlutterResult::instabilities`].
//!
//! Frequencies are damped frequencies |Im lambda| / 2 pi and damping ratios
//! -Re lambda / |lambda|.
//!
//! The p-k method on tabulated Q(ik) is in [`pk`]; worst-case search over parameter boxes and
//! the nonlinear verification runs are in [`worst`].

pub mod decouple;
pub mod job;
pub mod pk;
pub mod plots;
pub mod track;
pub mod worst;

use crate::LoadedAircraft;
use crate::atmosphere::Atmosphere;
use crate::dynamics::{Evaluator, quat_from_euler};
use crate::error::Error;
use crate::linearize::{LinearModel, eigen, linearize, modal_analysis_of};
use crate::model::{Model, Signals, StateRole};
use crate::spec::AircraftSpec;
use crate::spec::load::Located;
use crate::trim::{OperatingPoint, TrimRequest, TrimSettings, trim};
use nalgebra::Vector3;
use std::sync::Arc;
use track::C;

/// Default relative tolerance of the onset bisection.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;

/// Options of a stability sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct FlutterOptions {
    /// Geometric altitude (m).
    pub altitude: f64,
    /// Clamped (rigid-body states held) instead of free-free.
    pub clamped: bool,
    /// Relative tolerance of the onset bisection (default 1e-4).
    pub tolerance: f64,
    /// Trim settings (free-free).
    pub trim: TrimSettings,
    /// Worker threads for the linearizations and eigendecompositions (0: all available
    /// cores). The calling thread tracks the previous batch of points meanwhile.
    pub threads: usize,
    /// Eigensolver of the analysed matrices (default [`Eigensolver::Auto`]).
    pub eigensolver: Eigensolver,
}

/// Eigensolver of the analysed state matrices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Eigensolver {
    /// [`Eigensolver::Decoupled`] for systems with aerodynamic-lag states and at least
    /// [`DECOUPLED_MIN_STATES`] analysed states, [`Eigensolver::Dense`] otherwise.
    #[default]
    Auto,
    /// faer's dense nonsymmetric eigendecomposition of the whole matrix.
    Dense,
    /// Spectral decoupling of the lag states ([`decouple`]); falls back to the dense one at a
    /// point where its iterations do not converge.
    Decoupled,
}

/// Smallest analysed system for which [`Eigensolver::Auto`] decouples the lag states (below
/// it the dense decomposition takes a few milliseconds at most).
pub const DECOUPLED_MIN_STATES: usize = 100;

impl std::str::FromStr for Eigensolver {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "auto" => Ok(Self::Auto),
            "dense" => Ok(Self::Dense),
            "decoupled" => Ok(Self::Decoupled),
            _ => Err(Error::invalid(
                "eigensolver",
                format!("expected auto, dense or decoupled, found `{s}`"),
            )),
        }
    }
}

impl FlutterOptions {
    /// Free-free analysis at `altitude` with the defaults.
    pub fn at_altitude(altitude: f64) -> Self {
        Self {
            altitude,
            clamped: false,
            tolerance: DEFAULT_TOLERANCE,
            trim: TrimSettings::default(),
            threads: 0,
            eigensolver: Eigensolver::Auto,
        }
    }

    fn validate(&self) -> Result<(), Error> {
        if !(self.altitude.is_finite() && (-5000.0..=86_000.0).contains(&self.altitude)) {
            return Err(Error::InvalidSetting {
                field: "altitude".into(),
                message: format!("expected -5000 to 86000 m, found {}", self.altitude),
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance < 0.5) {
            return Err(Error::InvalidSetting {
                field: "tolerance".into(),
                message: format!(
                    "expected a relative tolerance in (0, 0.5), found {}",
                    self.tolerance
                ),
            });
        }
        self.trim.validate()
    }

    fn n_threads(&self) -> usize {
        if self.threads > 0 {
            self.threads
        } else {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        }
    }
}

/// What the sweep varies.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SweepParameter {
    /// True airspeed (m/s) at the altitude of the options.
    Airspeed,
    /// Gain of the control law `law` at true airspeed `airspeed` (m/s).
    Gain {
        /// Control-law name.
        law: String,
        /// True airspeed (m/s).
        airspeed: f64,
    },
}

/// Rebuild a model from a (modified) spec.
pub fn rebuild(source: Located<AircraftSpec>) -> Result<LoadedAircraft, Error> {
    let model = Arc::new(crate::model::build(&source)?);
    Ok(LoadedAircraft {
        model,
        source,
        parameters: vec![],
    })
}

/// The same aircraft with its control laws removed (the open loop).
pub fn open_loop(a: &LoadedAircraft) -> Result<LoadedAircraft, Error> {
    let mut s = a.source.clone();
    s.spec.control_laws.clear();
    let mut open = rebuild(s)?;
    open.parameters = a.parameters.clone();
    Ok(open)
}

/// Index of control law `law` in the spec.
pub fn law_index(a: &LoadedAircraft, law: &str) -> Result<usize, Error> {
    a.source
        .spec
        .control_laws
        .iter()
        .position(|c| c.name == law)
        .ok_or_else(|| Error::UnknownName {
            kind: "control law".into(),
            name: law.into(),
            known: if a.source.spec.control_laws.is_empty() {
                "none: the aircraft has no [[control_laws]]".into()
            } else {
                a.source
                    .spec
                    .control_laws
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        })
}

/// The aircraft with the gain of control law `law` set to `gain` (the parameter
/// `control_laws.LAW.gain`, [`crate::params`]).
pub fn with_gain(a: &LoadedAircraft, law: &str, gain: f64) -> Result<LoadedAircraft, Error> {
    law_index(a, law)?;
    crate::params::apply(
        a,
        &[(crate::params::named("control_laws", law, "gain"), gain)],
    )
}

/// Where the model is linearized.
#[derive(Debug, Clone)]
pub struct OperatingState {
    /// Full state.
    pub x: Vec<f64>,
    /// Inputs.
    pub u: Vec<f64>,
    /// The trim (free-free only).
    pub trim: Option<OperatingPoint>,
}

/// The level state at `airspeed` and `altitude` without trim (clamped analysis; module docs).
pub fn level_state(model: &Arc<Model>, airspeed: f64, altitude: f64) -> OperatingState {
    let mut e = Evaluator::new(Arc::clone(model));
    let ic = &model.initial;
    let mut x = vec![0.0; model.n_states()];
    let q = quat_from_euler(ic.euler[0], ic.euler[1], ic.euler[2]);
    e.set_rigid_state(
        &mut x,
        Vector3::new(ic.pos_n.x, ic.pos_n.y, -altitude),
        q,
        airspeed,
        ic.alpha,
        ic.beta,
        Vector3::zeros(),
    );
    let u = ic.inputs.clone();
    e.set_equilibrium(&mut x, &u);
    OperatingState { x, u, trim: None }
}

/// Trim (free-free) or level state (clamped) at `airspeed`.
pub fn operating_state(
    model: &Arc<Model>,
    airspeed: f64,
    opts: &FlutterOptions,
    warm: Option<&OperatingPoint>,
) -> Result<OperatingState, Error> {
    if !(airspeed.is_finite() && airspeed > 0.0) {
        return Err(Error::invalid(
            "airspeed",
            format!("expected a positive airspeed, found {airspeed}"),
        ));
    }
    if opts.clamped {
        return Ok(level_state(model, airspeed, opts.altitude));
    }
    let mut e = Evaluator::new(Arc::clone(model));
    let req = TrimRequest::level(airspeed, opts.altitude);
    let op = trim(&mut e, &req, &opts.trim, warm)
        .or_else(|first| match warm {
            // A warm start from a distant point can mislead; retry from the built-in guess.
            Some(_) => trim(&mut e, &req, &opts.trim, None),
            None => Err(first),
        })
        .map_err(|e| {
            Error::invalid(
                format!(
                    "flutter sweep: trim at {airspeed:.4} m/s, altitude {} m",
                    opts.altitude
                ),
                e.to_string(),
            )
        })?;
    Ok(OperatingState {
        x: op.x.clone(),
        u: op.u.clone(),
        trim: Some(op),
    })
}

/// The linear system analysed at one point.
#[derive(Debug, Clone)]
pub struct PointSystem {
    /// True airspeed (m/s).
    pub airspeed: f64,
    /// Mach number.
    pub mach: f64,
    /// Dynamic pressure (Pa).
    pub qbar: f64,
    /// The full linearization.
    pub lin: LinearModel,
    /// Indices (into `lin.states`) of the analysed states.
    pub kept: Vec<usize>,
    /// The analysed part of A, row-major `kept.len()` square.
    pub a: Vec<f64>,
    /// Positions (in the analysed part) of the aerodynamic-lag states.
    pub lag: Vec<usize>,
    /// Eigensolver ([`FlutterOptions::eigensolver`]).
    pub eigensolver: Eigensolver,
    /// Where it was linearized.
    pub state: OperatingState,
}

impl PointSystem {
    /// Number of analysed states.
    pub fn n(&self) -> usize {
        self.kept.len()
    }
    /// Names and units of the analysed states.
    pub fn states(&self) -> Signals {
        self.lin.states.select(&self.kept)
    }
    /// Roles of the analysed states.
    pub fn roles(&self) -> Vec<StateRole> {
        self.kept
            .iter()
            .map(|&i| self.lin.layout.states[i])
            .collect()
    }
    /// Eigenvalues and unit right eigenvectors of the analysed A.
    pub fn eigen(&self) -> Result<(Vec<C>, Vec<Vec<C>>), Error> {
        self.eigen_warm(None).map(|(vals, vecs, _)| (vals, vecs))
    }
    /// Whether [`Self::eigen`] tries the decoupled route first.
    pub fn decoupled(&self) -> bool {
        !self.lag.is_empty()
            && match self.eigensolver {
                Eigensolver::Auto => self.n() >= DECOUPLED_MIN_STATES,
                Eigensolver::Dense => false,
                Eigensolver::Decoupled => true,
            }
    }
    /// [`Self::eigen`] warm-started from the decoupling at a nearby flight condition; returns
    /// this point's decoupling (None where the dense decomposition was used).
    #[allow(clippy::type_complexity)]
    pub fn eigen_warm(
        &self,
        warm: Option<&decouple::Warm>,
    ) -> Result<(Vec<C>, Vec<Vec<C>>, Option<decouple::Warm>), Error> {
        if self.decoupled()
            && let Ok((vals, vecs, w, _)) = decouple::eigen(&self.a, self.n(), &self.lag, warm)
        {
            return Ok((vals, vecs, Some(w)));
        }
        let (vals, vecs) = eigen(&self.a, self.n())?;
        Ok((
            vals,
            vecs.iter().map(|v| track::normalized(v)).collect(),
            None,
        ))
    }
    /// The analysed part as a [`LinearModel`] (A only; B, C, D empty) for modal analysis.
    pub fn reduced_model(&self) -> LinearModel {
        LinearModel {
            states: self.states(),
            layout: crate::model::Layout {
                states: self.roles(),
                ..self.lin.layout.clone()
            },
            inputs: self.lin.inputs.clone(),
            outputs: self.lin.outputs.clone(),
            a: self.a.clone(),
            b: Vec::new(),
            c: Vec::new(),
            d: Vec::new(),
            x0: self.kept.iter().map(|&i| self.lin.x0[i]).collect(),
            u0: self.lin.u0.clone(),
            y0: self.lin.y0.clone(),
        }
    }
}

/// States analysed: clamped, all but the rigid-body states; free-free, all but those kinematic
/// states (x_n, y_n, psi) whose columns vanish outside the kinematic rows (module docs).
pub fn kept_states(lin: &LinearModel, clamped: bool) -> Vec<usize> {
    let n = lin.n();
    let roles = &lin.layout.states;
    if clamped {
        return (0..n).filter(|&i| !roles[i].is_rigid()).collect();
    }
    let mut drop: Vec<usize> = (0..n).filter(|&i| roles[i].is_kinematic()).collect();
    let scale = lin.a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    loop {
        let before = drop.len();
        let d2 = drop.clone();
        drop.retain(|&j| {
            (0..n).all(|i| d2.contains(&i) || lin.a[i * n + j].abs() <= 1e-13 * scale)
        });
        if drop.len() == before {
            break;
        }
    }
    (0..n).filter(|i| !drop.contains(i)).collect()
}

/// Linearize at `state` and keep the analysed part.
pub fn system_at_state(
    model: &Arc<Model>,
    airspeed: f64,
    state: OperatingState,
    opts: &FlutterOptions,
) -> Result<PointSystem, Error> {
    let mut e = Evaluator::new(Arc::clone(model));
    let lin = linearize(&mut e, &state.x, &state.u)?;
    let kept = kept_states(&lin, opts.clamped);
    let n = lin.n();
    let a: Vec<f64> = kept
        .iter()
        .flat_map(|&i| kept.iter().map(move |&j| (i, j)))
        .map(|(i, j)| lin.a[i * n + j])
        .collect();
    let air = Atmosphere::new().at_geometric(opts.altitude);
    // The decoupled eigensolver relies on a diagonal block of the aerodynamic states, which the
    // aerodynamic model reports.
    let diagonal = model.aero.structure().diagonal;
    let lag = (0..kept.len())
        .filter(|&k| {
            diagonal && matches!(lin.layout.states[kept[k]], StateRole::Aerodynamic { .. })
        })
        .collect();
    Ok(PointSystem {
        airspeed,
        mach: airspeed / air.speed_of_sound,
        qbar: 0.5 * air.density * airspeed * airspeed,
        lin,
        kept,
        a,
        lag,
        eigensolver: opts.eigensolver,
        state,
    })
}

/// Trim (or level state) and linearize at `airspeed`.
pub fn point_system(
    model: &Arc<Model>,
    airspeed: f64,
    opts: &FlutterOptions,
    warm: Option<&OperatingPoint>,
) -> Result<PointSystem, Error> {
    let st = operating_state(model, airspeed, opts, warm)?;
    system_at_state(model, airspeed, st, opts)
}

/// Kind of an instability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InstabilityKind {
    /// A complex pair crosses to a positive real part.
    Flutter,
    /// A real root crosses zero.
    Divergence,
}

/// One onset of instability.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Instability {
    /// Flutter or divergence.
    pub kind: InstabilityKind,
    /// Label of the track.
    pub mode: String,
    /// Onset value of the sweep parameter (airspeed in m/s, or gain).
    pub parameter: f64,
    /// True airspeed at the onset (m/s).
    pub airspeed: f64,
    /// Mach number at the onset.
    pub mach: f64,
    /// Dynamic pressure at the onset (Pa).
    pub qbar: f64,
    /// Damped frequency at the onset (Hz).
    pub frequency_hz: f64,
    /// Eigenvalue at the onset (interpolated; Re = 0).
    pub eigenvalue: C,
    /// Final bisection bracket of the parameter.
    pub bracket: (f64, f64),
    /// Number of bisection steps.
    pub bisections: usize,
    /// Whether the track is a rigid-body flight-mechanics mode (not a headline result).
    pub flight_mechanics: bool,
    /// The elastic mode with the largest share M_k |eta_k|^2 in the critical eigenvector.
    pub dominant_mode: Option<String>,
    /// Unit eigenvector at the upper end of the bracket (analysed states).
    #[serde(skip)]
    pub eigenvector: Vec<C>,
}

/// One point of the sweep.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct SweepPoint {
    /// Value of the sweep parameter.
    pub parameter: f64,
    /// True airspeed (m/s).
    pub airspeed: f64,
    /// Mach number.
    pub mach: f64,
    /// Dynamic pressure (Pa).
    pub qbar: f64,
}

/// A tracked eigenvalue over the sweep.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrackedMode {
    /// Label (classification at the first point).
    pub name: String,
    /// Eigenvalue (re, im) per sweep point.
    pub values: Vec<C>,
}

impl TrackedMode {
    /// Damped frequency |Im| / 2 pi (Hz) at point `i`.
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.values[i].1.abs() / (2.0 * std::f64::consts::PI)
    }
    /// Damping ratio -Re / |lambda| at point `i` (0 for a zero root).
    pub fn damping_ratio(&self, i: usize) -> f64 {
        let (re, im) = self.values[i];
        let m = re.hypot(im);
        if m > 0.0 { -re / m } else { 0.0 }
    }
}

/// Result of a stability sweep.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FlutterResult {
    /// What was swept.
    pub parameter: SweepParameter,
    /// Clamped or free-free.
    pub clamped: bool,
    /// Altitude (m).
    pub altitude: f64,
    /// Relative bisection tolerance.
    pub tolerance: f64,
    /// Sweep points (possibly truncated, see `warnings`).
    pub points: Vec<SweepPoint>,
    /// Reported tracks.
    pub modes: Vec<TrackedMode>,
    /// Every onset found, in order of the parameter.
    pub instabilities: Vec<Instability>,
    /// Tracks that grow at the first point (not searched).
    pub unstable_at_start: Vec<String>,
    /// Names of the analysed states.
    pub states: Vec<String>,
    /// Warnings (truncated sweep, ...).
    pub warnings: Vec<String>,
    /// How the eigenvalues of the sweep and bisection points were computed.
    pub eigensolver: EigenCount,
}

/// Points whose eigenvalues came from each eigensolver ([`FlutterOptions::eigensolver`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct EigenCount {
    /// Points decomposed by decoupling the lag states ([`decouple`]).
    pub decoupled_points: usize,
    /// Points decomposed densely (by choice, or where the decoupling did not converge).
    pub dense_points: usize,
}

impl EigenCount {
    fn add(&mut self, decoupled: bool) {
        if decoupled {
            self.decoupled_points += 1;
        } else {
            self.dense_points += 1;
        }
    }
}

impl FlutterResult {
    /// The lowest flutter onset of a track that is not a flight-mechanics mode.
    pub fn flutter(&self) -> Option<&Instability> {
        self.headline(InstabilityKind::Flutter)
    }
    /// The lowest divergence onset of a track that is not a flight-mechanics mode.
    pub fn divergence(&self) -> Option<&Instability> {
        self.headline(InstabilityKind::Divergence)
    }
    fn headline(&self, kind: InstabilityKind) -> Option<&Instability> {
        self.instabilities
            .iter()
            .filter(|i| i.kind == kind && !i.flight_mechanics)
            .min_by(|a, b| a.parameter.total_cmp(&b.parameter))
    }
    /// A tracked mode by name.
    pub fn mode(&self, name: &str) -> Option<&TrackedMode> {
        self.modes.iter().find(|m| m.name == name)
    }
    /// Range of the sweep parameter.
    pub fn range(&self) -> (f64, f64) {
        (
            self.points.first().map(|p| p.parameter).unwrap_or(f64::NAN),
            self.points.last().map(|p| p.parameter).unwrap_or(f64::NAN),
        )
    }
}

/// Whether an eigenvalue grows (module docs).
#[inline]
pub fn growing(v: C) -> bool {
    v.0 > 1e-9 * v.0.hypot(v.1).max(1e-3)
}

/// Labels of flight-mechanics modes (module docs).
pub fn is_flight_mechanics(label: &str) -> bool {
    [
        "kinematic",
        "height",
        "phugoid",
        "spiral",
        "dutch roll",
        "roll subsidence",
        "longitudinal",
        "lateral",
    ]
    .iter()
    .any(|p| label.starts_with(p))
}

fn not_searched(label: &str) -> bool {
    label.starts_with("kinematic") || label.starts_with("height")
}

/// The family of systems along the sweep.
struct Family<'a> {
    base: &'a LoadedAircraft,
    parameter: &'a SweepParameter,
    opts: &'a FlutterOptions,
}

impl Family<'_> {
    /// Model and airspeed at parameter value `p`.
    fn at(&self, p: f64) -> Result<(Arc<Model>, f64), Error> {
        match self.parameter {
            SweepParameter::Airspeed => Ok((Arc::clone(&self.base.model), p)),
            SweepParameter::Gain { law, airspeed } => {
                Ok((with_gain(self.base, law, p)?.model, *airspeed))
            }
        }
    }
    fn state(
        &self,
        p: f64,
        warm: Option<&OperatingPoint>,
    ) -> Result<(Arc<Model>, f64, OperatingState), Error> {
        let (m, v) = self.at(p)?;
        let st = operating_state(&m, v, self.opts, warm)?;
        Ok((m, v, st))
    }
}

struct Evaluated {
    sys: PointSystem,
    vals: Vec<C>,
    /// Unit eigenvectors; in a sweep past the first point moved into `shapes`.
    vecs: Vec<Vec<C>>,
    /// The eigenvectors as tracking shapes (sweep points past the first).
    shapes: Option<track::Shapes>,
    /// Decomposed by decoupling (not densely).
    decoupled: bool,
}

fn evaluate(
    model: &Arc<Model>,
    v: f64,
    st: OperatingState,
    opts: &FlutterOptions,
    warm: &mut WarmStart,
) -> Result<Evaluated, Error> {
    let sys = system_at_state(model, v, st, opts)?;
    let guess = warm.guess(v);
    let (vals, vecs, next) = sys.eigen_warm(guess.as_ref())?;
    // A point that fell back to the dense decomposition keeps the older warm starts.
    let decoupled = next.is_some();
    if let Some(next) = next {
        warm.push(v, next);
    }
    Ok(Evaluated {
        sys,
        vals,
        vecs,
        shapes: None,
        decoupled,
    })
}

/// The last decouplings along a sweep (airspeed, solution), extrapolated (quadratically, from
/// the last three) to the next airspeed as the start of its iterations.
#[derive(Default, Clone)]
struct WarmStart {
    history: Vec<(f64, decouple::Warm)>,
}

/// Points kept for the extrapolation of [`WarmStart`].
const WARM_POINTS: usize = 3;

impl WarmStart {
    fn guess(&self, v: f64) -> Option<decouple::Warm> {
        let (last, _) = self.history.last()?;
        let pts: Vec<(f64, &decouple::Warm)> = self.history.iter().map(|(p, w)| (*p, w)).collect();
        // Extrapolate at most two spacings ahead; further (a thread's next chunk), the last
        // solution itself is the better start.
        let spacing = pts
            .len()
            .checked_sub(2)
            .map_or(f64::INFINITY, |k| last - pts[k].0);
        if v - last > 2.0 * spacing {
            return Some(pts[pts.len() - 1].1.clone());
        }
        Some(decouple::Warm::extrapolate(&pts, v))
    }
    fn push(&mut self, v: f64, w: decouple::Warm) {
        // A repeated or backward value (bisection, a new chunk) restarts the history.
        if self.history.last().is_some_and(|(p, _)| !(v > *p)) {
            self.history.clear();
        }
        if self.history.len() == WARM_POINTS {
            self.history.remove(0);
        }
        self.history.push((v, w));
    }
}

/// `f` over `items` on up to `states.len()` scoped threads, results in order. Thread k takes
/// the k-th contiguous chunk in order and carries `states[k]` (a warm start) from item to item.
fn par_map<T: Sync, S: Send, R: Send>(
    items: &[T],
    states: &mut [S],
    f: impl Fn(&T, &mut S) -> R + Sync,
) -> Vec<R> {
    let run = |c: &[T], st: &mut S| c.iter().map(|x| f(x, st)).collect::<Vec<R>>();
    if states.len() <= 1 || items.len() <= 1 {
        return match states.first_mut() {
            Some(st) => run(items, st),
            None => Vec::new(),
        };
    }
    let chunk = items.len().div_ceil(states.len());
    let run = &run;
    std::thread::scope(|s| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .zip(states.iter_mut())
            .map(|(c, st)| s.spawn(move || run(c, st)))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    })
}

/// Sweep points per thread in one batch of [`sweep`] (consecutive points share warm starts).
const POINTS_PER_THREAD: usize = 6;

/// Labels of all eigenvalues at the first point (module docs).
fn labels(model: &Model, ev: &Evaluated) -> Result<Vec<String>, Error> {
    let red = ev.sys.reduced_model();
    // The eigenpairs of the point are those of `red.a` (the analysed matrix).
    let infos = modal_analysis_of(model, &red, &ev.vals, &ev.vecs);
    let n = ev.vals.len();
    let names = red.states.names();
    let roles = &red.layout.states;
    let mut label = vec![String::new(); n];
    let mut used = vec![false; infos.len()];
    for i in 0..n {
        let (re, im) = ev.vals[i];
        if im < 0.0 {
            continue;
        }
        let best = (0..infos.len()).filter(|&k| !used[k]).min_by(|&a, &b| {
            let da = (infos[a].re - re).hypot(infos[a].im - im);
            let db = (infos[b].re - re).hypot(infos[b].im - im);
            da.total_cmp(&db)
        });
        let mut l = match best {
            Some(k) => {
                used[k] = true;
                infos[k].mode.clone()
            }
            None => "other".into(),
        };
        if l.starts_with("elastic") || l == "other" || l.is_empty() {
            l = refine_label(model, &names, roles, &ev.vecs[i], ev.vals[i]).unwrap_or(l);
        }
        label[i] = l;
    }
    // Conjugates: the label of the partner.
    for i in 0..n {
        let (re, im) = ev.vals[i];
        if im >= 0.0 {
            continue;
        }
        let partner = (0..n).filter(|&j| ev.vals[j].1 > 0.0).min_by(|&a, &b| {
            let da = (ev.vals[a].0 - re).hypot(ev.vals[a].1 + im);
            let db = (ev.vals[b].0 - re).hypot(ev.vals[b].1 + im);
            da.total_cmp(&db)
        });
        label[i] = partner
            .map(|j| format!("{} (2nd root)", label[j]))
            .unwrap_or_else(|| "other".into());
    }
    Ok(label)
}

/// Labels of a closed-loop system from the open loop at the same point: the open-loop
/// eigenvalues are classified ([`labels`]) and assigned to the closed-loop ones by eigenvector
/// correlation over the common states (Hungarian method); closed-loop roots without a good
/// open-loop partner (cost above 0.9, e.g. the control-law states) keep their own label.
fn closed_loop_labels(
    fam: &Family,
    p0: f64,
    ev: &Evaluated,
    own: Vec<String>,
) -> Result<Vec<String>, Error> {
    let base = match fam.parameter {
        SweepParameter::Airspeed => fam.base.clone(),
        SweepParameter::Gain { law, .. } => with_gain(fam.base, law, p0)?,
    };
    let open = open_loop(&base)?;
    let (_, v) = fam.at(p0)?;
    let st = operating_state(&open.model, v, fam.opts, None)?;
    let oev = evaluate(&open.model, v, st, fam.opts, &mut WarmStart::default())?;
    let olab = labels(&open.model, &oev)?;
    let cn = ev.sys.roles();
    let on = oev.sys.roles();
    let common: Vec<(usize, usize)> = cn
        .iter()
        .enumerate()
        .filter_map(|(i, n)| on.iter().position(|o| o == n).map(|j| (i, j)))
        .collect();
    let restrict = |v: &[C], closed_side: bool| -> Vec<C> {
        track::normalized(
            &common
                .iter()
                .map(|&(i, j)| if closed_side { v[i] } else { v[j] })
                .collect::<Vec<_>>(),
        )
    };
    let cv: Vec<Vec<C>> = ev.vecs.iter().map(|v| restrict(v, true)).collect();
    let ov: Vec<Vec<C>> = oev.vecs.iter().map(|v| restrict(v, false)).collect();
    let n = cv.len();
    let no = ov.len();
    // All n x n MACs (hundreds of thousands at 606 states) by the tracking's kernel.
    let (cs, os) = (track::Shapes::new(&cv), track::Shapes::new(&ov));
    let floor = track::floor_of(&ev.vals);
    let mut c = vec![0.9; n * n];
    for i in 0..n {
        for j in 0..no.min(n) {
            c[i * n + j] = track::cost_with(cs.mac(i, &os, j), ev.vals[i], oev.vals[j], floor);
        }
    }
    let h = track::hungarian(&c, n);
    Ok((0..n)
        .map(|i| {
            let j = h[i];
            if j < no && c[i * n + j] < 0.9 {
                olab[j].clone()
            } else {
                own[i].clone()
            }
        })
        .collect())
}

/// Lag or control-law label when those states dominate the eigenvector.
fn refine_label(
    model: &Model,
    names: &[String],
    roles: &[StateRole],
    v: &[C],
    lam: C,
) -> Option<String> {
    let lam_abs = lam.0.hypot(lam.1).max(1e-9);
    let mut el = 0.0;
    let mut lag = (0.0, 0.0, usize::MAX);
    let mut law = 0.0;
    let mut law_best = (0.0, usize::MAX);
    for (i, role) in roles.iter().enumerate() {
        let m2 = v[i].0 * v[i].0 + v[i].1 * v[i].1;
        match role {
            StateRole::ModalDisplacement { .. } => el += m2,
            StateRole::ModalRate { .. } => el += m2 / (lam_abs * lam_abs),
            StateRole::Aerodynamic { .. } => {
                lag.0 += m2;
                if m2 > lag.1 {
                    lag.1 = m2;
                    lag.2 = i;
                }
            }
            StateRole::ControlLaw { .. } => {
                law += m2;
                if m2 > law_best.0 {
                    law_best = (m2, i);
                }
            }
            _ => {}
        }
    }
    let el = el.sqrt();
    if lag.0.sqrt() > 10.0 * el && lag.0 >= law && lag.2 != usize::MAX {
        return Some(format!("lag: {}", names[lag.2]));
    }
    if law.sqrt() > 10.0 * (el + lag.0.sqrt()) && law_best.1 != usize::MAX {
        let StateRole::ControlLaw { law: l, .. } = roles[law_best.1] else {
            return None;
        };
        return Some(format!("control law: {}", model.control_laws.laws[l].name));
    }
    None
}

/// The modal displacement with the largest share M_k |eta_k|^2 in the eigenvector `v` over
/// states with `roles`: (its position in `v`, the mode).
pub fn dominant_modal(model: &Model, roles: &[StateRole], v: &[C]) -> Option<(usize, usize)> {
    let mut best: Option<(f64, usize, usize)> = None;
    for (i, role) in roles.iter().enumerate() {
        if let StateRole::ModalDisplacement { mode } = *role {
            let e = model.structure.modes[mode].mass * (v[i].0 * v[i].0 + v[i].1 * v[i].1);
            if best.is_none_or(|(b, _, _)| e > b) {
                best = Some((e, i, mode));
            }
        }
    }
    best.map(|(_, i, k)| (i, k))
}

fn dominant_mode(model: &Model, roles: &[StateRole], v: &[C]) -> Option<String> {
    dominant_modal(model, roles, v).map(|(_, k)| model.structure.modes[k].name.clone())
}

fn make_unique(labels: &mut [String]) {
    let mut seen: std::collections::BTreeMap<String, usize> = Default::default();
    for l in labels.iter_mut() {
        let c = seen.entry(l.clone()).or_insert(0);
        *c += 1;
        if *c > 1 {
            *l = format!("{l} ({c})");
        }
    }
}

/// A bracket end: parameter, eigenvalue, unit eigenvector, operating state (lower end).
#[derive(Clone)]
struct End {
    p: f64,
    val: C,
    vec: Vec<C>,
    trim: Option<OperatingPoint>,
}

/// Values finite and strictly increasing, positive airspeeds, a known law (module docs).
fn check_sweep(
    aircraft: &LoadedAircraft,
    parameter: &SweepParameter,
    values: &[f64],
    opts: &FlutterOptions,
) -> Result<(), Error> {
    opts.validate()?;
    if values.is_empty() {
        return Err(Error::invalid("sweep", "no sweep values"));
    }
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() || (i > 0 && !(v > values[i - 1])) {
            return Err(Error::invalid(
                "sweep",
                format!("values must be finite and strictly increasing (value {i}: {v})"),
            ));
        }
    }
    match parameter {
        SweepParameter::Airspeed => {
            if !(values[0] > 0.0) {
                return Err(Error::invalid(
                    "sweep",
                    format!("airspeeds must be positive, found {}", values[0]),
                ));
            }
        }
        SweepParameter::Gain { law, airspeed } => {
            law_index(aircraft, law)?;
            if !(airspeed.is_finite() && *airspeed > 0.0) {
                return Err(Error::invalid(
                    "gain sweep",
                    format!("airspeed must be positive, found {airspeed}"),
                ));
            }
        }
    }
    Ok(())
}

/// The operating states along the sweep (sequential, each warm-started from the previous
/// trim); the sweep is truncated (with a warning) at the first point that cannot be trimmed.
#[allow(clippy::type_complexity)]
fn operating_states(
    fam: &Family,
    values: &[f64],
    warnings: &mut Vec<String>,
) -> Result<Vec<(Arc<Model>, f64, OperatingState)>, Error> {
    let mut states: Vec<(Arc<Model>, f64, OperatingState)> = Vec::with_capacity(values.len());
    for (i, &p) in values.iter().enumerate() {
        let warm = states.last().and_then(|s| s.2.trim.as_ref());
        match fam.state(p, warm) {
            Ok(s) => states.push(s),
            Err(e) if i == 0 => return Err(e),
            Err(e) => {
                warnings.push(format!(
                    "sweep truncated at {} of {} points (stops at {}): {e}",
                    i,
                    values.len(),
                    values[i - 1]
                ));
                break;
            }
        }
    }
    Ok(states)
}

/// The sweep point of parameter `p` at airspeed `v` and the analysis altitude.
fn sweep_point(air: &crate::atmosphere::AirState, p: f64, v: f64) -> SweepPoint {
    SweepPoint {
        parameter: p,
        airspeed: v,
        mach: v / air.speed_of_sound,
        qbar: 0.5 * air.density * v * v,
    }
}

/// The tracking of the eigenvalues from point to point (module docs).
#[derive(Default)]
struct Tracker {
    tracks: Vec<Vec<C>>,
    /// Vectors of the tracks at the last point: track t has row `cur_row[t]` of `cur_shapes`.
    cur_shapes: track::Shapes,
    cur_row: Vec<usize>,
    label: Vec<String>,
    state_names: Vec<String>,
    state_roles: Vec<StateRole>,
    /// Crossings: track -> (lo end, hi end).
    crossing: Vec<Option<(End, End)>>,
    start_growing: Vec<bool>,
    prev_trim: Option<OperatingPoint>,
}

impl Tracker {
    /// The first point: labels (from the open loop for a closed-loop model) and one track per
    /// eigenvalue.
    fn first(&mut self, fam: &Family, p0: f64, m: &Model, ev: &Evaluated) -> Result<(), Error> {
        let n = ev.vals.len();
        self.label = labels(m, ev)?;
        if !m.control_laws.is_empty() {
            let open = std::mem::take(&mut self.label);
            self.label = closed_loop_labels(fam, p0, ev, open)?;
        }
        self.state_names = ev.sys.states().names();
        self.state_roles = ev.sys.roles();
        self.tracks = ev.vals.iter().map(|&l| vec![l]).collect();
        self.crossing = vec![None; n];
        self.start_growing = ev.vals.iter().map(|&l| growing(l)).collect();
        self.cur_shapes = track::Shapes::new(&ev.vecs);
        self.cur_row = (0..n).collect();
        self.prev_trim = ev.sys.state.trim.clone();
        Ok(())
    }

    /// Point `i` (> 0) of `values`: assign its eigenpairs to the tracks and note the first
    /// interval where a track starts to grow.
    fn next(&mut self, values: &[f64], i: usize, mut ev: Evaluated) -> Result<(), Error> {
        if ev.vals.len() != self.tracks.len() {
            return Err(Error::invalid(
                "sweep",
                format!(
                    "the number of states changed along the sweep ({} -> {})",
                    self.tracks.len(),
                    ev.vals.len()
                ),
            ));
        }
        let prev_vals: Vec<C> = self.tracks.iter().map(|t| t[t.len() - 1]).collect();
        let shapes = ev
            .shapes
            .take()
            .ok_or_else(|| Error::invalid("sweep", "internal: a point without tracking shapes"))?;
        let perm = track::assign_shapes(
            &prev_vals,
            &self.cur_shapes,
            &self.cur_row,
            &ev.vals,
            &shapes,
        );
        for (t, &j) in perm.iter().enumerate() {
            let val = ev.vals[j];
            if self.crossing[t].is_none()
                && !self.start_growing[t]
                && growing(val)
                && !growing(prev_vals[t])
                && !not_searched(&self.label[t])
            {
                self.crossing[t] = Some((
                    End {
                        p: values[i - 1],
                        val: prev_vals[t],
                        vec: self.cur_shapes.vector(self.cur_row[t]),
                        trim: self.prev_trim.clone(),
                    },
                    End {
                        p: values[i],
                        val,
                        vec: shapes.vector(j),
                        trim: None,
                    },
                ));
            }
            self.tracks[t].push(val);
        }
        self.cur_shapes = shapes;
        self.cur_row = perm;
        self.prev_trim = ev.sys.state.trim.clone();
        Ok(())
    }
}

/// Stability sweep of `aircraft` over `values` of `parameter` (module docs).
pub fn sweep(
    aircraft: &LoadedAircraft,
    parameter: &SweepParameter,
    values: &[f64],
    opts: &FlutterOptions,
) -> Result<FlutterResult, Error> {
    check_sweep(aircraft, parameter, values, opts)?;
    let fam = Family {
        base: aircraft,
        parameter,
        opts,
    };
    let mut warnings = Vec::new();
    let mut count = EigenCount::default();
    let states = operating_states(&fam, values, &mut warnings)?;
    let np = states.len();
    let threads = opts.n_threads();
    let air = Atmosphere::new().at_geometric(opts.altitude);
    let mut points = Vec::with_capacity(np);
    let mut tr = Tracker::default();
    let batch = threads.max(1) * POINTS_PER_THREAD;
    let mut warm: Vec<WarmStart> = vec![WarmStart::default(); threads.max(1)];
    // Batches of consecutive points are evaluated in parallel; while the workers evaluate
    // batch b + 1, this thread tracks batch b.
    let eval_batch = |range: std::ops::Range<usize>, warm: &mut Vec<WarmStart>| {
        let items: Vec<usize> = range.collect();
        let evs = par_map(&items, warm, |&i, warm: &mut WarmStart| {
            let (m, v, st) = &states[i];
            let mut ev = evaluate(m, *v, st.clone(), opts, warm)?;
            if i > 0 {
                // Past the first point the tracking needs the eigenpairs and the trim only:
                // free the matrices (about 6 MB per point at 606 states) while the batch waits.
                for mat in [
                    &mut ev.sys.a,
                    &mut ev.sys.lin.a,
                    &mut ev.sys.lin.b,
                    &mut ev.sys.lin.c,
                    &mut ev.sys.lin.d,
                ] {
                    *mat = Vec::new();
                }
                // The tracking shapes, built here on the worker rather than on the tracking
                // thread.
                ev.shapes = Some(track::Shapes::new(&std::mem::take(&mut ev.vecs)));
            }
            Ok(ev)
        });
        // The first thread of the next batch starts where the last chunk of this one ended;
        // the others continue from their own last point.
        let last = warm.len() - 1;
        if last > 0 && items.len() > items.len().div_ceil(warm.len()) * last {
            warm[0] = warm[last].clone();
        }
        evs
    };
    let mut idx = 0;
    let mut pending = Some(eval_batch(0..batch.min(np), &mut warm));
    while let Some(evs) = pending.take() {
        let end = idx + evs.len();
        let next = end..(end + batch).min(np);
        let (next_evs, tracked) = std::thread::scope(|s| {
            let worker = (!next.is_empty()).then(|| s.spawn(|| eval_batch(next, &mut warm)));
            let tracked = (|| -> Result<(), Error> {
                for (k, ev) in evs.into_iter().enumerate() {
                    let i = idx + k;
                    let ev = ev?;
                    count.add(ev.decoupled);
                    let (ref m, v, _) = states[i];
                    points.push(sweep_point(&air, values[i], v));
                    if i == 0 {
                        tr.first(&fam, values[0], m, &ev)?;
                    } else {
                        tr.next(values, i, ev)?;
                    }
                }
                Ok(())
            })();
            let next_evs =
                worker.map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
            (next_evs, tracked)
        });
        tracked?;
        pending = next_evs;
        idx = end;
    }
    tr.cur_shapes = track::Shapes::default();
    finish_sweep(&fam, tr, points, warnings, count, &air)
}

/// The reported tracks, the refined onsets and the result of a tracked sweep.
fn finish_sweep(
    fam: &Family,
    mut tr: Tracker,
    points: Vec<SweepPoint>,
    warnings: Vec<String>,
    mut count: EigenCount,
    air: &crate::atmosphere::AirState,
) -> Result<FlutterResult, Error> {
    let (parameter, opts) = (fam.parameter, fam.opts);
    let reported: Vec<bool> = tr
        .tracks
        .iter()
        .map(|t| t[0].1 >= 0.0 || t.iter().any(|v| v.1 == 0.0))
        .collect();
    let mut names: Vec<String> = tr.label.clone();
    make_unique(&mut names);
    let unstable_at_start: Vec<String> = (0..tr.tracks.len())
        .filter(|&t| reported[t] && tr.start_growing[t])
        .map(|t| names[t].clone())
        .collect();
    let mut instabilities = Vec::new();
    for t in 0..tr.tracks.len() {
        if !reported[t] {
            continue;
        }
        let Some((lo, hi)) = tr.crossing[t].clone() else {
            continue;
        };
        let (lo, hi, steps) = refine(fam, lo, hi, opts, &mut count)?;
        let (m, vh) = fam.at(hi.p)?;
        let onset = Onset {
            lo,
            hi,
            steps,
            name: names[t].clone(),
            label: &tr.label[t],
        };
        instabilities.push(onset.instability(parameter, &m, vh, &tr.state_roles, air));
    }
    instabilities.sort_by(|a, b| a.parameter.total_cmp(&b.parameter));
    let modes = (0..tr.tracks.len())
        .filter(|&t| reported[t])
        .map(|t| TrackedMode {
            name: names[t].clone(),
            values: std::mem::take(&mut tr.tracks[t]),
        })
        .collect();
    Ok(FlutterResult {
        parameter: parameter.clone(),
        clamped: opts.clamped,
        altitude: opts.altitude,
        tolerance: opts.tolerance,
        points,
        modes,
        instabilities,
        unstable_at_start,
        states: tr.state_names,
        warnings,
        eigensolver: count,
    })
}

/// A refined bracket of one track.
struct Onset<'a> {
    lo: End,
    hi: End,
    steps: usize,
    name: String,
    label: &'a str,
}

impl Onset<'_> {
    /// The instability: the zero of Re interpolated linearly in the bracket (module docs).
    fn instability(
        self,
        parameter: &SweepParameter,
        m: &Model,
        vh: f64,
        roles: &[StateRole],
        air: &crate::atmosphere::AirState,
    ) -> Instability {
        let (lo, hi) = (&self.lo, &self.hi);
        let tt = if hi.val.0 != lo.val.0 {
            (-lo.val.0 / (hi.val.0 - lo.val.0)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let p = lo.p + tt * (hi.p - lo.p);
        let v = match parameter {
            SweepParameter::Airspeed => p,
            SweepParameter::Gain { .. } => vh,
        };
        let im = lo.val.1.abs() + tt * (hi.val.1.abs() - lo.val.1.abs());
        let kind = if hi.val.1 == 0.0 {
            InstabilityKind::Divergence
        } else {
            InstabilityKind::Flutter
        };
        let flutter = kind == InstabilityKind::Flutter;
        let sp = sweep_point(air, p, v);
        Instability {
            kind,
            mode: self.name,
            parameter: p,
            airspeed: v,
            mach: sp.mach,
            qbar: sp.qbar,
            frequency_hz: if flutter {
                im / (2.0 * std::f64::consts::PI)
            } else {
                0.0
            },
            eigenvalue: (0.0, if flutter { im } else { 0.0 }),
            bracket: (lo.p, hi.p),
            bisections: self.steps,
            flight_mechanics: is_flight_mechanics(self.label),
            dominant_mode: dominant_mode(m, roles, &hi.vec),
            eigenvector: self.hi.vec,
        }
    }
}

/// Bisect a bracket (lo not growing, hi growing) to the tolerance.
fn refine(
    fam: &Family,
    mut lo: End,
    mut hi: End,
    opts: &FlutterOptions,
    count: &mut EigenCount,
) -> Result<(End, End, usize), Error> {
    let mut steps = 0;
    while hi.p - lo.p > opts.tolerance * lo.p.abs().max(hi.p.abs()) && steps < 60 {
        let mid = 0.5 * (lo.p + hi.p);
        let (m, v, st) = fam.state(mid, lo.trim.as_ref())?;
        let trim_mid = st.trim.clone();
        let ev = evaluate(&m, v, st, opts, &mut WarmStart::default())?;
        count.add(ev.decoupled);
        let j = track::best_match(&lo.vec, lo.val, &ev.vals, &ev.vecs);
        let e = End {
            p: mid,
            val: ev.vals[j],
            vec: ev.vecs[j].clone(),
            trim: trim_mid,
        };
        if growing(e.val) {
            hi = e;
        } else {
            lo = e;
        }
        steps += 1;
    }
    Ok((lo, hi, steps))
}

/// Eigenvalue of the system at `airspeed` that best continues the unit eigenvector `vec` with
/// eigenvalue near `val` (for predictions at given speeds, e.g. [`worst::verify`]).
pub fn follow(sys: &PointSystem, vec: &[C], val: C) -> Result<(C, Vec<C>), Error> {
    let (vals, vecs) = sys.eigen()?;
    let j = track::best_match(vec, val, &vals, &vecs);
    Ok((vals[j], vecs[j].clone()))
}
