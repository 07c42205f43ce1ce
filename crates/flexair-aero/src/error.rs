//! The error type of flexair-aero: one enum, [`AeroError`], for every module.
//!
//! Table and quasi-steady GAF construction (`table`, `gaf`) and the unsteady-aerodynamics
//! numerics (`complex`, `rfa`, `minstate`, `pk_method`, `typical_section`) validate their
//! input and return one of these variants instead of panicking.

/// Errors of flexair-aero.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AeroError {
    // Lookup tables and quasi-steady GAF matrices.
    /// A table needs 1 to 3 axes.
    #[error("a table needs 1 to 3 variables, found {found}")]
    TableDimension {
        /// Number of axes given.
        found: usize,
    },
    /// Breakpoint list and variable list differ in length.
    #[error("{variables} variables but {breakpoints} breakpoint lists")]
    AxisCount {
        /// Variables.
        variables: usize,
        /// Breakpoint lists.
        breakpoints: usize,
    },
    /// An axis has no breakpoints.
    #[error("breakpoints of axis {axis} are empty")]
    EmptyAxis {
        /// Axis index.
        axis: usize,
    },
    /// Breakpoints are not strictly increasing.
    #[error(
        "breakpoints of axis {axis} must be strictly increasing: element {index} ({value}) does not exceed element {} ({previous})", index - 1
    )]
    NotIncreasing {
        /// Axis index.
        axis: usize,
        /// Index of the offending breakpoint.
        index: usize,
        /// Its value.
        value: f64,
        /// The previous value.
        previous: f64,
    },
    /// Wrong number of table values.
    #[error("expected {expected} values (product of the breakpoint counts), found {found}")]
    ValueCount {
        /// Expected count.
        expected: usize,
        /// Found count.
        found: usize,
    },
    /// A table value or GAF matrix entry is NaN or infinite.
    #[error("value {index} is not finite")]
    NonFiniteValue {
        /// Index.
        index: usize,
    },
    // Rational function approximations, p-k, Theodorsen and the typical section.
    /// The table of reduced frequencies (or matrices) is empty.
    #[error("no data: {what} is empty")]
    EmptyData {
        /// Which input was empty.
        what: &'static str,
    },
    /// Reduced frequencies must be strictly increasing.
    #[error(
        "reduced frequencies must be strictly increasing: k[{index}] = {value} does not exceed k[{}] = {previous}",
        index - 1
    )]
    FrequenciesNotIncreasing {
        /// Index of the offending frequency (> 0).
        index: usize,
        /// The frequency before it.
        previous: f64,
        /// The offending frequency.
        value: f64,
    },
    /// Reduced frequencies must be non-negative.
    #[error("reduced frequency k[{index}] = {value} is negative")]
    NegativeFrequency {
        /// Index of the offending frequency.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{what} contains a non-finite value at index {index}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index (frequency index, or flat index for matrices).
        index: usize,
    },
    /// Two lists that must have the same length do not.
    #[error("length mismatch for {what}: expected {expected}, found {found}")]
    LengthMismatch {
        /// Which list.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// A matrix does not have the required shape.
    #[error(
        "size mismatch for {what} (index {index}): expected {}x{}, found {}x{}",
        expected.0, expected.1, found.0, found.1
    )]
    SizeMismatch {
        /// Which matrix.
        what: &'static str,
        /// Index in its list (0 for a single matrix).
        index: usize,
        /// Expected (rows, columns).
        expected: (usize, usize),
        /// Actual (rows, columns).
        found: (usize, usize),
    },
    /// Lag roots must be strictly positive (stable lag poles `s_bar = -beta`).
    #[error("lag root beta[{index}] = {value} must be positive and finite")]
    NonPositiveLagRoot {
        /// Index of the root.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Two lag roots coincide (the fit would be singular).
    #[error("lag roots beta[{first}] and beta[{second}] are equal ({value})")]
    DuplicateLagRoot {
        /// Index of the first occurrence.
        first: usize,
        /// Index of the second occurrence.
        second: usize,
        /// The common value.
        value: f64,
    },
    /// Too few data for the number of unknowns of the least-squares problem.
    #[error(
        "underdetermined fit: {unknowns} unknown coefficients per entry but only {equations} independent equations (add reduced frequencies or reduce lag terms)"
    )]
    Underdetermined {
        /// Unknowns per least-squares problem.
        unknowns: usize,
        /// Equations available.
        equations: usize,
    },
    /// The exact-at-zero constraint needs a tabulated point at k = 0.
    #[error(
        "the constraint A0 = Re Q(0) needs the first tabulated reduced frequency to be 0 (found {first_k})"
    )]
    ZeroFrequencyMissing {
        /// The first tabulated k.
        first_k: f64,
    },
    /// The exact-match frequency lies outside the tabulated reduced frequencies (or is not
    /// finite).
    #[error(
        "the exact-match frequency k = {k} lies outside the tabulated reduced frequencies [{k_min}, {k_max}] (inside, Q is interpolated by a natural cubic spline)"
    )]
    MatchFrequencyOutOfRange {
        /// The requested frequency.
        k: f64,
        /// Smallest tabulated k.
        k_min: f64,
        /// Largest tabulated k.
        k_max: f64,
    },
    /// A weight is negative or not finite.
    #[error("weight {what}[{index}] = {value} must be finite and non-negative")]
    InvalidWeight {
        /// Which weight list.
        what: &'static str,
        /// Index.
        index: usize,
        /// Value.
        value: f64,
    },
    /// A scalar parameter is out of its valid range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A matrix that must be invertible is (numerically) singular.
    #[error("{what} is singular (or numerically singular)")]
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// The eigenvalue solver failed.
    #[error("eigenvalue computation failed for {what}")]
    EigenFailed {
        /// Which problem.
        what: &'static str,
    },
    /// An iteration did not converge.
    #[error("{what} did not converge in {iterations} iterations")]
    NoConvergence {
        /// Which iteration.
        what: &'static str,
        /// Iterations performed.
        iterations: usize,
    },
    /// No stability crossing in the given speed range.
    #[error("no {what} found between U = {u_min} and U = {u_max}")]
    NoCrossing {
        /// "flutter" or "divergence".
        what: &'static str,
        /// Lower end of the range.
        u_min: f64,
        /// Upper end of the range.
        u_max: f64,
    },
}
