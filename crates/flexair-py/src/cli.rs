//! The `flexair` command from the Python package: `flexair._cli:main` (a console script of the
//! wheel) hands `sys.argv` to [`_cli_main`], which runs the same code as the `flexair` binary
//! (`flexair_cli::run`) with the GIL released and returns its exit status.

use pyo3::prelude::*;

/// Run the flexair command line `argv` (program name first) and return the exit status.
#[pyfunction]
pub fn _cli_main(py: Python<'_>, argv: Vec<String>) -> u8 {
    py.detach(|| flexair_cli::run(argv))
}
