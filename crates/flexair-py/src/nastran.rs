//! `flexair._flexair._import_nastran`: the core's Nastran import
//! (`flexair_core::nastran::import`) for `flexair.nastran.from_nastran`, which reads OP2/BDF
//! files with pyNastran and passes the numbers here, so that the Python route writes the file
//! the `flexair import nastran` command writes for the same data.

use crate::convert::{EigenvalueRow, EigenvectorRows, nastran_request, to_py};
use crate::errors::{IntoPyResult, guard};
use flexair_core::nastran::import::{GafWritten, import};
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Write a clamped aircraft file from Nastran modes (an F06 file, or the eigenvalue rows and
/// eigenvectors of an OP2 file) and an optional QHH OP4 file; returns a summary dict
/// (`modes`, `rigid_dropped`, `points`, `gaf`: `none` | `referenced` | `inline`, `inline_reason`).
/// Not part of the API: call `flexair.nastran.from_nastran`.
#[pyfunction]
#[pyo3(signature = (out, *, f06=None, eigenvalues=None, eigenvectors=None, modes_source=None,
    grid_positions=None, positions_source=None, grids=None, op4=None, op4_name=None, mkaero=None,
    refc=None, rigid_modes=None, damping=0.0, symmetry=None, basic_frame=None, name=None))]
#[allow(clippy::too_many_arguments)]
pub fn _import_nastran(
    py: Python<'_>,
    out: PathBuf,
    f06: Option<PathBuf>,
    eigenvalues: Option<Vec<EigenvalueRow>>,
    eigenvectors: Option<Vec<EigenvectorRows>>,
    modes_source: Option<String>,
    grid_positions: Option<BTreeMap<u64, [f64; 3]>>,
    positions_source: Option<String>,
    grids: Option<Vec<u64>>,
    op4: Option<PathBuf>,
    op4_name: Option<String>,
    mkaero: Option<Vec<(f64, Vec<f64>)>>,
    refc: Option<f64>,
    rigid_modes: Option<usize>,
    damping: f64,
    symmetry: Option<String>,
    basic_frame: Option<String>,
    name: Option<String>,
) -> PyResult<Py<PyAny>> {
    guard(py, || {
        let req = nastran_request(
            py,
            out,
            f06,
            eigenvalues,
            eigenvectors,
            modes_source,
            grid_positions,
            positions_source,
            grids,
            op4,
            op4_name,
            mkaero,
            refc,
            rigid_modes,
            damping,
            symmetry,
            basic_frame,
            name,
        )?;
        let s = py.detach(|| import(&req)).py(py)?;
        let (gaf, why) = match &s.gaf {
            GafWritten::None => ("none", None),
            GafWritten::Referenced => ("referenced", None),
            GafWritten::Inline(w) => ("inline", Some(w.clone())),
        };
        to_py(
            py,
            &serde_json::json!({
                "out": req.out.display().to_string(),
                "modes": s.modes,
                "rigid_dropped": s.rigid_dropped,
                "points": s.points,
                "gaf": gaf,
                "inline_reason": why,
            }),
        )
    })
}
