//! flexair-aero: aerodynamic models for flexible aircraft, free of any aircraft-model types.
//!
//! - [`table`]: 1-3 D lookup tables (multilinear, clamp or linear extrapolation);
//! - [`buildup`]: the rigid coefficient build-up (sums of constants or tables times factors);
//! - [`kernel`]: run-time dispatched SIMD matrix-vector products for the right-hand side (the
//!   generalized aerodynamic force products of flexair-core);
//! - [`complex`]: small complex-matrix helpers of the unsteady-aerodynamics modules;
//! - [`theodorsen`]: Theodorsen's function and its Bessel functions;
//! - [`rfa`], [`minstate`]: Roger and minimum-state rational function approximations fitted to
//!   tabulated `Q(ik)`, with their lag-state realisations;
//! - [`spline`]: natural cubic splines in k (interpolation of tabulated `Q(ik)`);
//! - [`pk_method`]: the p-k method (flutter in the frequency domain) and eigenvalues of the
//!   time-domain lag-state model;
//! - [`typical_section`]: the pitch-plunge typical-section reference case;
//! - [`error`]: the crate's one error enum, [`AeroError`].
//!
//! Variables are referred to by index into a caller-owned slice, so the caller (flexair-core)
//! decides what `alpha` or `elevator` means.

pub mod buildup;
pub mod complex;
pub mod error;
pub mod kernel;
pub mod minstate;
pub mod pk_method;
pub mod rfa;
pub mod spline;
pub mod table;
pub mod theodorsen;
pub mod typical_section;

pub use error::AeroError;
