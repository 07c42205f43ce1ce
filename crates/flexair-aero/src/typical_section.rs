//! The pitch-plunge typical section (Hodges & Pierce, *Introduction to
//! Structural Dynamics and Aeroelasticity*, ch. 5; reference case
//! `shared/reference/typical-section.md`) as reusable code.
//!
//! # Structure
//!
//! Degrees of freedom `xi = [h / b, theta]` (plunge `h` positive down, pitch
//! `theta` nose up), mass per span `m = mu rho pi b^2`, `I_P = m b^2 r^2`,
//! `x_theta = e - a`, `omega_h = sigma omega_theta`:
//!
//! ```text
//! M = [ m b^2           m b^2 x_theta ]      K = [ m b^2 omega_h^2   0                    ]
//!     [ m b^2 x_theta   I_P           ]          [ 0                 I_P omega_theta^2    ]
//! ```
//!
//! (the plunge equation multiplied by `b`, so that the generalized forces are
//! `[-L b, M_P]`, work-conjugate to `[h/b, theta]`).
//!
//! # Aerodynamics
//!
//! Theodorsen's lift `L` and moment `M_P` (reference document) with
//! `s_bar = s b / U` give `[-L b, M_P] = q Q(s_bar) xi`, `q = rho U^2 / 2`:
//!
//! ```text
//! Q(s_bar) = 2 pi b^2 { N1 s_bar + N2 s_bar^2 + 2 f C(s_bar) (w0 + w1 s_bar) }
//! N1 = [0, -1; 0, -(1/2 - a)],   N2 = [-1, a; a, -(1/8 + a^2)]
//! f  = [-1; a + 1/2],   w0 = [0, 1],   w1 = [1, 1/2 - a]
//! ```
//!
//! (`w0 + w1 s_bar` is the three-quarter-chord downwash over `U`, `f` the
//! lift/moment distribution). On the frequency axis `s_bar = i k` and `C` is
//! Theodorsen's `C(k)` ([`Aerodynamics::Theodorsen`]), Jones' approximation
//! ([`Aerodynamics::Jones`]), or `C = 1` ([`Aerodynamics::QuasiSteady`]);
//! [`Aerodynamics::Steady`] keeps only `Q(0) = 4 pi b^2 f w0`.
//!
//! For a lift-deficiency function of the form `C = 1 - sum_l c_l s/(s + beta_l)`
//! (Jones), `Q` is exactly a Roger model with the same roots:
//! `A0 = 4 pi b^2 f w0`, `A1 = 2 pi b^2 (N1 + 2 (1 - sum c_l) f w1)`,
//! `A2 = 2 pi b^2 N2`, `A_{l+2} = 4 pi b^2 c_l f (beta_l w1 - w0)`
//! (from `C s = (1 - sum c_l) s + sum c_l beta_l s/(s + beta_l)`).
//!
//! Static divergence (steady aerodynamics): `K_thth - q 4 pi b^2 (a + 1/2) = 0`,
//! i.e. `U_D / (b omega_theta) = sqrt(mu r^2 / (2 (1/2 + a)))`.

use crate::complex::CMat;
use crate::error::AeroError;
use crate::pk_method::{
    FlutterPoint, InstabilityKind, PkOptions, StructuralModel, aeroelastic_state_matrix,
    eigenvalues_real, pk_flutter_speed, state_space_critical_speed,
};
use crate::rfa::{RationalAero, RogerModel, TabulatedGaf};
use crate::theodorsen::{JONES_COEFFICIENTS, JONES_LAG_ROOTS, jones, theodorsen};
use faer::{Mat, c64};
use std::f64::consts::PI;

/// Which unsteady aerodynamics the section uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aerodynamics {
    /// Exact Theodorsen `C(k)` (frequency domain only).
    Theodorsen,
    /// R.T. Jones' two-lag approximation of `C`.
    Jones,
    /// `C = 1`, apparent-mass and damping terms kept.
    QuasiSteady,
    /// Steady: `Q = Q(0)` at every frequency.
    Steady,
}

/// Typical-section parameters (nondimensional `a, e, mu, r2, sigma` plus the
/// dimensional scales `b`, `omega_theta`, `rho`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TypicalSection {
    /// Elastic axis aft of mid-chord, in semichords.
    pub a: f64,
    /// Centre of mass aft of mid-chord, in semichords.
    pub e: f64,
    /// Mass ratio `m / (rho pi b^2)`.
    pub mu: f64,
    /// `I_P / (m b^2)`.
    pub r2: f64,
    /// `omega_h / omega_theta`.
    pub sigma: f64,
    /// Semichord (m).
    pub b: f64,
    /// Pitch natural frequency (rad/s).
    pub omega_theta: f64,
    /// Air density (kg/m^3).
    pub rho: f64,
}

impl TypicalSection {
    /// The reference case: `a = -1/5, e = -1/10, mu = 20, r^2 = 6/25,
    /// sigma = 2/5`, with `b = 1`, `omega_theta = 1`, `rho = 1` (so speeds are
    /// reduced velocities `U / (b omega_theta)`).
    pub fn reference() -> Self {
        Self {
            a: -0.2,
            e: -0.1,
            mu: 20.0,
            r2: 6.0 / 25.0,
            sigma: 0.4,
            b: 1.0,
            omega_theta: 1.0,
            rho: 1.0,
        }
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`AeroError::InvalidParameter`] for non-finite values or
    /// non-positive `mu, r2, sigma, b, omega_theta, rho`.
    pub fn validate(&self) -> Result<(), AeroError> {
        for (name, v) in [("a", self.a), ("e", self.e)] {
            if !v.is_finite() {
                return Err(AeroError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite",
                });
            }
        }
        for (name, v) in [
            ("mu", self.mu),
            ("r2", self.r2),
            ("sigma", self.sigma),
            ("b", self.b),
            ("omega_theta", self.omega_theta),
            ("rho", self.rho),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(AeroError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        Ok(())
    }

    /// `x_theta = e - a`.
    pub fn x_theta(&self) -> f64 {
        self.e - self.a
    }

    /// Mass per span `m = mu rho pi b^2`.
    pub fn mass_per_span(&self) -> f64 {
        self.mu * self.rho * PI * self.b * self.b
    }

    /// Speed `U` from reduced velocity `V = U / (b omega_theta)`.
    pub fn speed(&self, reduced_velocity: f64) -> f64 {
        reduced_velocity * self.b * self.omega_theta
    }

    /// Reduced velocity `U / (b omega_theta)`.
    pub fn reduced_velocity(&self, speed: f64) -> f64 {
        speed / (self.b * self.omega_theta)
    }

    /// Closed-form divergence reduced velocity `sqrt(mu r^2 / (2 (1/2 + a)))`
    /// (NaN if `a <= -1/2`, where there is no divergence).
    pub fn divergence_reduced_velocity(&self) -> f64 {
        let d = 2.0 * (0.5 + self.a);
        if d > 0.0 {
            (self.mu * self.r2 / d).sqrt()
        } else {
            f64::NAN
        }
    }

    /// Structural matrices for `xi = [h/b, theta]` (module docs).
    ///
    /// # Errors
    /// [`AeroError::InvalidParameter`].
    pub fn structure(&self) -> Result<StructuralModel, AeroError> {
        self.validate()?;
        let m = self.mass_per_span();
        let b2 = self.b * self.b;
        let ip = m * b2 * self.r2;
        let xt = self.x_theta();
        let wh = self.sigma * self.omega_theta;
        let mass = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) => m * b2,
            (1, 1) => ip,
            _ => m * b2 * xt,
        });
        let stiff = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) => m * b2 * wh * wh,
            (1, 1) => ip * self.omega_theta * self.omega_theta,
            _ => 0.0,
        });
        StructuralModel::new(mass, None, stiff)
    }

    /// `Q(s_bar)` for a given value `c` of the lift-deficiency function.
    pub fn aero_matrix_with(&self, s: c64, c: c64) -> CMat {
        let a = self.a;
        let s2 = s * s;
        let f = [-1.0, a + 0.5];
        // downwash w0 + w1 s
        let w = [s, c64::new(1.0, 0.0) + s * (0.5 - a)];
        let n1 = [[0.0, -1.0], [0.0, -(0.5 - a)]];
        let n2 = [[-1.0, a], [a, -(0.125 + a * a)]];
        let scale = 2.0 * PI * self.b * self.b;
        Mat::from_fn(2, 2, |i, j| {
            (s * n1[i][j] + s2 * n2[i][j] + c * w[j] * (2.0 * f[i])) * scale
        })
    }

    /// `Q(ik)` on the frequency axis for the chosen aerodynamics.
    pub fn aero_matrix(&self, k: f64, aero: Aerodynamics) -> CMat {
        let s = c64::new(0.0, k);
        match aero {
            Aerodynamics::Theodorsen => self.aero_matrix_with(s, theodorsen(k)),
            Aerodynamics::Jones => self.aero_matrix_with(s, jones(k)),
            Aerodynamics::QuasiSteady => self.aero_matrix_with(s, c64::new(1.0, 0.0)),
            Aerodynamics::Steady => self.aero_matrix_with(c64::new(0.0, 0.0), c64::new(1.0, 0.0)),
        }
    }

    /// Tabulates `Q(ik)` at the reduced frequencies `k`.
    ///
    /// # Errors
    /// Table validation errors (see [`TabulatedGaf::validate`]).
    pub fn tabulate(&self, k: Vec<f64>, aero: Aerodynamics) -> Result<TabulatedGaf, AeroError> {
        self.validate()?;
        TabulatedGaf::from_fn(k, |kk| self.aero_matrix(kk, aero))
    }

    /// Exact Roger model of the section for a lift-deficiency function
    /// `C = 1 - sum_l c_l s/(s + beta_l)` (module docs).
    ///
    /// # Errors
    /// [`AeroError::LengthMismatch`], lag-root errors.
    pub fn roger_from_lift_deficiency(
        &self,
        coeffs: &[f64],
        roots: &[f64],
    ) -> Result<RogerModel, AeroError> {
        self.validate()?;
        if coeffs.len() != roots.len() {
            return Err(AeroError::LengthMismatch {
                what: "lift-deficiency coefficients (one per lag root)",
                expected: roots.len(),
                found: coeffs.len(),
            });
        }
        let a = self.a;
        let f = [-1.0, a + 0.5];
        let w0 = [0.0, 1.0];
        let w1 = [1.0, 0.5 - a];
        let n1 = [[0.0, -1.0], [0.0, -(0.5 - a)]];
        let n2 = [[-1.0, a], [a, -(0.125 + a * a)]];
        let sc = 2.0 * PI * self.b * self.b;
        let csum: f64 = coeffs.iter().sum();
        let mut mats = vec![
            Mat::from_fn(2, 2, |i, j| sc * 2.0 * f[i] * w0[j]),
            Mat::from_fn(2, 2, |i, j| {
                sc * (n1[i][j] + 2.0 * (1.0 - csum) * f[i] * w1[j])
            }),
            Mat::from_fn(2, 2, |i, j| sc * n2[i][j]),
        ];
        for (&cl, &bl) in coeffs.iter().zip(roots.iter()) {
            mats.push(Mat::from_fn(2, 2, |i, j| {
                sc * 2.0 * cl * f[i] * (bl * w1[j] - w0[j])
            }));
        }
        RogerModel::new(roots.to_vec(), mats)
    }

    /// The rational model of the chosen aerodynamics: Jones (2 lags, exact),
    /// quasi-steady (no lags), steady (`A0` only).
    ///
    /// # Errors
    /// [`AeroError::InvalidParameter`] for [`Aerodynamics::Theodorsen`],
    /// which is not rational (fit it with [`crate::rfa::fit_roger`]).
    pub fn rational_model(&self, aero: Aerodynamics) -> Result<RogerModel, AeroError> {
        match aero {
            Aerodynamics::Jones => {
                self.roger_from_lift_deficiency(&JONES_COEFFICIENTS, &JONES_LAG_ROOTS)
            }
            Aerodynamics::QuasiSteady => self.roger_from_lift_deficiency(&[], &[]),
            Aerodynamics::Steady => {
                let qs = self.roger_from_lift_deficiency(&[], &[])?;
                let a0 = qs.a()[0].clone();
                RogerModel::new(vec![], vec![a0, Mat::zeros(2, 2), Mat::zeros(2, 2)])
            }
            Aerodynamics::Theodorsen => Err(AeroError::InvalidParameter {
                name: "aerodynamics",
                value: f64::NAN,
                reason: "exact Theodorsen aerodynamics have no finite rational realisation; fit an RFA",
            }),
        }
    }

    /// State matrix at speed `u` with a rational aerodynamic model (state
    /// `[h/b, theta, (h/b)', theta', lag states]`; see [`crate::pk_method`]).
    ///
    /// # Errors
    /// As [`aeroelastic_state_matrix`].
    pub fn state_matrix(&self, aero: &dyn RationalAero, u: f64) -> Result<Mat<f64>, AeroError> {
        aeroelastic_state_matrix(&self.structure()?, aero, self.rho, self.b, u)
    }

    /// Eigenvalues (1/s) of [`TypicalSection::state_matrix`].
    ///
    /// # Errors
    /// As [`TypicalSection::state_matrix`], [`AeroError::EigenFailed`].
    pub fn eigenvalues(&self, aero: &dyn RationalAero, u: f64) -> Result<Vec<c64>, AeroError> {
        eigenvalues_real(&self.state_matrix(aero, u)?)
    }

    /// p-k flutter point for the chosen aerodynamics, searching the reduced
    /// velocities `reduced_velocities` (increasing).
    ///
    /// # Errors
    /// As [`pk_flutter_speed`].
    pub fn pk_flutter(
        &self,
        aero: Aerodynamics,
        reduced_velocities: &[f64],
        options: &PkOptions,
    ) -> Result<FlutterPoint, AeroError> {
        let speeds: Vec<f64> = reduced_velocities.iter().map(|&v| self.speed(v)).collect();
        pk_flutter_speed(
            &self.structure()?,
            |k| self.aero_matrix(k, aero),
            self.rho,
            self.b,
            &speeds,
            options,
        )
    }

    /// State-space critical speed (flutter or divergence) with a rational
    /// model, searching the reduced velocities `reduced_velocities`.
    ///
    /// # Errors
    /// As [`state_space_critical_speed`].
    pub fn state_space_critical(
        &self,
        aero: &dyn RationalAero,
        reduced_velocities: &[f64],
        kind: InstabilityKind,
        speed_tol: f64,
    ) -> Result<FlutterPoint, AeroError> {
        let speeds: Vec<f64> = reduced_velocities.iter().map(|&v| self.speed(v)).collect();
        let structure = self.structure()?;
        state_space_critical_speed(
            |u| aeroelastic_state_matrix(&structure, aero, self.rho, self.b, u),
            &speeds,
            kind,
            self.b,
            speed_tol,
        )
    }
}
