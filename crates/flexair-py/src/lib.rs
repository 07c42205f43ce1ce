//! Python bindings of flexair (module `flexair`, native part `flexair._flexair`).
//!
//! Glue only: newtypes around core results ([`results`], [`simulator`]), conversions
//! ([`convert`]) and one error mapping ([`errors::to_py_err`]). Every computation is the same
//! core call as the CLI command of the same name, with the same defaults, so Python and CLI
//! results are identical; long calls release the GIL.

pub mod aircraft;
pub mod cli;
pub mod convert;
pub mod errors;
pub mod flutter;
pub mod log;
pub mod matrices;
pub mod nastran;
pub mod pickle;
pub mod results;
pub mod simulator;

use pyo3::prelude::*;

/// Native part of the flexair Python module; import `flexair` instead.
#[pymodule]
#[pyo3(name = "_flexair")]
fn flexair_native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<aircraft::PyAircraft>()?;
    m.add_class::<results::PyOperatingPoint>()?;
    m.add_class::<results::PyLinearModel>()?;
    m.add_class::<results::PySimResult>()?;
    m.add_class::<simulator::PySimulator>()?;
    m.add_class::<flutter::PyFlutterResult>()?;
    m.add_function(wrap_pyfunction!(pickle::_unpickle, m)?)?;
    m.add_function(wrap_pyfunction!(log::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(matrices::read_op4, m)?)?;
    m.add_function(wrap_pyfunction!(nastran::_import_nastran, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_testing_panic, m)?)?;
    m.add_function(wrap_pyfunction!(cli::_cli_main, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
