//! The design gust of CS 25.341(a) (EASA CS-25; the same criteria as 14 CFR 25.341(a) in SI
//! units) (docs/environment.md, *Discrete gusts*).
//!
//! - Shape: U = U_ds / 2 (1 - cos(pi s / H)) for 0 <= s <= 2 H, H the gust gradient (the
//!   distance to the peak), 9 m <= H <= 107 m.
//! - Design gust velocity U_ds = U_ref F_g (H / 107)^(1/6) (m/s EAS).
//! - Reference gust velocity U_ref at V_C: 17.07 m/s EAS at sea level, reduced linearly to
//!   13.41 m/s EAS at 4 572 m and further to 6.36 m/s EAS at 18 288 m (held above; held at the
//!   sea-level value below it). At V_D half those values. Between V_C and V_D flexair
//!   interpolates the factor linearly in equivalent airspeed, from 1 at V_C to 0.5 at V_D (the
//!   regulation gives the two end points only).
//! - Flight profile alleviation factor F_g = 0.5 (F_gz + F_gm) at sea level, F_gz = 1 - Z_mo /
//!   76 200 m, F_gm = sqrt(R2 tan(pi R1 / 4)), R1 = MLW / MTOW, R2 = MZFW / MTOW; F_g rises
//!   linearly from the sea-level value to 1 at Z_mo (the maximum operating altitude) and is 1
//!   above it.
//! - The gust acts as a true (not equivalent) air velocity: U_TAS = U_EAS sqrt(rho0 / rho).
//!
//! Continuous turbulence, CS 25.341(b) ([`turbulence_intensity`]): the limit turbulence
//! intensity U_sigma = U_sigma,ref F_g (m/s TAS), U_sigma,ref = 27.43 m/s TAS at sea level,
//! linear to 24.08 m/s at 7 315 m and constant above (to 18 288 m); at V_D half, linear in
//! equivalent airspeed between V_C and V_D ([`speed_factor`], the same rule as above); the von
//! Karman spectrum with scale length L = 762 m ([`TURBULENCE_SCALE_M`]). Limit loads
//! P = P_1g +- U_sigma A-bar.

/// Smallest gust gradient H (m) of CS 25.341(a)(3) (30 ft).
pub const H_MIN: f64 = 9.0;
/// Largest gust gradient H (m) (350 ft).
pub const H_MAX: f64 = 107.0;

/// Reference gust velocity U_ref (m/s EAS) at V_C and geometric altitude `h` (m).
pub fn reference_velocity(h: f64) -> f64 {
    const PTS: [(f64, f64); 3] = [(0.0, 17.07), (4572.0, 13.41), (18_288.0, 6.36)];
    if h <= PTS[0].0 {
        return PTS[0].1;
    }
    for w in PTS.windows(2) {
        let ((h0, u0), (h1, u1)) = (w[0], w[1]);
        if h <= h1 {
            return u0 + (u1 - u0) * (h - h0) / (h1 - h0);
        }
    }
    PTS[2].1
}

/// The speed factor on U_ref: 1 at or below V_C, 0.5 at or above V_D, linear in equivalent
/// airspeed between (all speeds EAS, m/s).
pub fn speed_factor(v_eas: f64, vc: f64, vd: f64) -> f64 {
    if v_eas <= vc {
        1.0
    } else if v_eas >= vd {
        0.5
    } else {
        1.0 - 0.5 * (v_eas - vc) / (vd - vc)
    }
}

/// The masses and altitude of the flight profile alleviation factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlleviationData {
    /// Maximum operating altitude Z_mo (m).
    pub z_mo: f64,
    /// Maximum landing weight (kg).
    pub mlw: f64,
    /// Maximum take-off weight (kg).
    pub mtow: f64,
    /// Maximum zero-fuel weight (kg).
    pub mzfw: f64,
}

impl AlleviationData {
    /// F_g at sea level: 0.5 (F_gz + F_gm).
    pub fn sea_level(&self) -> f64 {
        let fgz = 1.0 - self.z_mo / 76_200.0;
        let r1 = self.mlw / self.mtow;
        let r2 = self.mzfw / self.mtow;
        let fgm = (r2 * (std::f64::consts::PI * r1 / 4.0).tan()).sqrt();
        0.5 * (fgz + fgm)
    }

    /// F_g at geometric altitude `h` (m): linear from the sea-level value to 1 at Z_mo.
    pub fn at(&self, h: f64) -> f64 {
        let f0 = self.sea_level();
        if h >= self.z_mo {
            1.0
        } else if h <= 0.0 {
            f0
        } else {
            f0 + (1.0 - f0) * h / self.z_mo
        }
    }
}

/// Design gust velocity U_ds (m/s EAS) for gradient `h_gust` (m) at altitude `h` (m) with the
/// alleviation factor `fg` and the speed factor `speed` ([`speed_factor`]).
pub fn design_velocity_eas(h_gust: f64, h: f64, fg: f64, speed: f64) -> f64 {
    reference_velocity(h) * speed * fg * (h_gust / 107.0).powf(1.0 / 6.0)
}

/// The scale length of the von Karman spectrum of CS 25.341(b) (2 500 ft).
pub const TURBULENCE_SCALE_M: f64 = 762.0;

/// Reference turbulence intensity U_sigma,ref (m/s TAS) of CS 25.341(b) at V_C and geometric
/// altitude `h` (m): 27.43 at sea level, linear to 24.08 at 7 315 m, constant above (and the
/// sea-level value below it).
pub fn reference_turbulence_intensity(h: f64) -> f64 {
    const H1: f64 = 7315.0;
    if h <= 0.0 {
        27.43
    } else if h >= H1 {
        24.08
    } else {
        27.43 + (24.08 - 27.43) * h / H1
    }
}

/// The limit turbulence intensity U_sigma (m/s TAS) at altitude `h` (m) with the alleviation
/// factor `fg` and the speed factor `speed` ([`speed_factor`]).
pub fn turbulence_intensity(h: f64, fg: f64, speed: f64) -> f64 {
    reference_turbulence_intensity(h) * fg * speed
}
