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
mod labels;
pub mod pk;
pub mod plots;
mod sweep;
pub mod track;
pub mod worst;

use crate::LoadedAircraft;
use crate::dynamics::{Environment, Evaluator, quat_from_euler};
use crate::error::Error;
use crate::linearize::{LinearModel, eigen, linearize, modal_analysis_of};
use crate::model::{Model, Signals, StateRole};
use crate::spec::AircraftSpec;
use crate::spec::load::Located;
use crate::trim::{OperatingPoint, TrimRequest, TrimSettings, trim};
use nalgebra::Vector3;
use std::sync::Arc;
use track::C;

pub use labels::dominant_modal;
pub use sweep::sweep;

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
    /// A sweep point that cannot be trimmed is an error (default false: it is skipped and
    /// listed in [`FlutterResult::skipped`]).
    pub strict: bool,
    /// The environment (atmosphere, gravity, constant wind; a time-varying wind field is not
    /// used). Default: U.S. Standard Atmosphere 1976, standard gravity, calm.
    pub environment: Environment,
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
            strict: false,
            environment: Environment::default(),
        }
    }

    /// A fresh evaluator of `model` in the options' steady environment.
    pub fn evaluator(&self, model: &Arc<Model>) -> Evaluator {
        let mut e = Evaluator::new(Arc::clone(model));
        e.env = self.environment.steady();
        e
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
    level_state_in(model, airspeed, altitude, &Environment::default())
}

/// [`level_state`] in the steady part of `env`.
pub fn level_state_in(
    model: &Arc<Model>,
    airspeed: f64,
    altitude: f64,
    env: &Environment,
) -> OperatingState {
    let mut e = Evaluator::new(Arc::clone(model));
    e.env = env.steady();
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
        return Ok(level_state_in(
            model,
            airspeed,
            opts.altitude,
            &opts.environment,
        ));
    }
    let mut e = opts.evaluator(model);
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
            disturbances: Signals::default(),
            b_w: Vec::new(),
            d_w: Vec::new(),
            disturbance_x_m: Vec::new(),
            disturbance_delay_s: Vec::new(),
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
    let mut e = opts.evaluator(model);
    let lin = linearize(&mut e, &state.x, &state.u)?;
    let kept = kept_states(&lin, opts.clamped);
    let n = lin.n();
    let a: Vec<f64> = kept
        .iter()
        .flat_map(|&i| kept.iter().map(move |&j| (i, j)))
        .map(|(i, j)| lin.a[i * n + j])
        .collect();
    let air = opts.environment.atmosphere.at_geometric(opts.altitude);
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
    /// The mode that goes unstable: the track's label for flutter; for divergence the
    /// dominant elastic mode (`elastic: NAME`) when there is one, since the real root that
    /// passes through zero is often tracked from a lag or rigid root (or is one of several
    /// real roots split from an elastic pair, `elastic: NAME (3)`).
    pub mode: String,
    /// Name of the track in [`FlutterResult::modes`].
    pub track: String,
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
    /// Sweep points (without the `skipped` ones).
    pub points: Vec<SweepPoint>,
    /// Reported tracks.
    pub modes: Vec<TrackedMode>,
    /// Every onset found, in order of the parameter.
    pub instabilities: Vec<Instability>,
    /// Tracks that grow at the first point (not searched).
    pub unstable_at_start: Vec<String>,
    /// Names of the analysed states.
    pub states: Vec<String>,
    /// Warnings (skipped points, ...).
    pub warnings: Vec<String>,
    /// Sweep points that could not be trimmed and were left out of `points`.
    pub skipped: Vec<SkippedPoint>,
    /// How the eigenvalues of the sweep and bisection points were computed.
    pub eigensolver: EigenCount,
}

/// A sweep point left out because it cannot be trimmed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkippedPoint {
    /// Swept parameter (airspeed in m/s, or gain).
    pub parameter: f64,
    /// True airspeed (m/s).
    pub airspeed: f64,
    /// Why (the trim's error).
    pub reason: String,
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

/// Points of one warm-start chain: the eigensolver of a chain's points starts from the
/// previous point's solution; the first point of a chain from its seed.
const CHAIN_POINTS: usize = 6;

/// Chains per batch of [`sweep`]: a fixed number, so that which point starts from which solution
/// (and so every digit of the result) does not depend on the number of threads. At most this
/// many threads evaluate a batch.
const CHAINS_PER_BATCH: usize = 8;

/// `f` over `items` in chains of [`CHAIN_POINTS`] consecutive items, each chain carrying its
/// own copy of `seed` from item to item, on up to `threads` scoped threads (chain j on thread
/// j mod threads), results in order. Returns the state at the end of the last chain. The
/// results depend on `items`, `seed` and `f` only, never on `threads`.
fn chain_map<T: Sync, S: Clone + Send + Sync, R: Send>(
    items: &[T],
    seed: &S,
    threads: usize,
    f: impl Fn(&T, &mut S) -> R + Sync,
) -> (Vec<R>, S) {
    let chains: Vec<&[T]> = items.chunks(CHAIN_POINTS).collect();
    let run = |c: &[T]| {
        let mut st = seed.clone();
        let r: Vec<R> = c.iter().map(|x| f(x, &mut st)).collect();
        (r, st)
    };
    let threads = threads.clamp(1, chains.len().max(1));
    let mut done: Vec<Option<(Vec<R>, S)>> = (0..chains.len()).map(|_| None).collect();
    if threads == 1 {
        for (d, c) in done.iter_mut().zip(&chains) {
            *d = Some(run(c));
        }
    } else {
        let (run, chains) = (&run, &chains);
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads)
                .map(|k| {
                    s.spawn(move || {
                        (k..chains.len())
                            .step_by(threads)
                            .map(|j| (j, run(chains[j])))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            for h in handles {
                for (j, r) in h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)) {
                    done[j] = Some(r);
                }
            }
        });
    }
    let mut last = seed.clone();
    let mut out = Vec::with_capacity(items.len());
    for (r, st) in done.into_iter().flatten() {
        out.extend(r);
        last = st;
    }
    (out, last)
}

/// Eigenvalue of the system at `airspeed` that best continues the unit eigenvector `vec` with
/// eigenvalue near `val` (for predictions at given speeds, e.g. [`worst::verify`]).
pub fn follow(sys: &PointSystem, vec: &[C], val: C) -> Result<(C, Vec<C>), Error> {
    let (vals, vecs) = sys.eigen()?;
    let j = track::best_match(vec, val, &vals, &vecs);
    Ok((vals[j], vecs[j].clone()))
}
