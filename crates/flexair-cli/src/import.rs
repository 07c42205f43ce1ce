//! `flexair import nastran`: a clamped aircraft file from a Nastran SOL 103 listing (F06) and,
//! optionally, the modal aerodynamic matrices QHH of a SOL 145/146 run (OP4). The arguments are
//! parsed here; the reading and the writing are `flexair_core::nastran::import` (shared with
//! the Python route). docs/nastran.md describes the mapping.

use flexair_core::Error;
use flexair_core::nastran::import::{
    BasicFrame, GafWritten, NastranImport, import, parse_grid_xyz, parse_mkaero, read_f06,
};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// `flexair import ...`
#[derive(Debug, clap::Args)]
pub struct ImportArgs {
    #[command(subcommand)]
    what: ImportWhat,
}

#[derive(Debug, clap::Subcommand)]
enum ImportWhat {
    /// A clamped aircraft file from a Nastran SOL 103 F06 (modes, shapes) and a QHH OP4.
    Nastran(NastranArgs),
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Frame {
    /// x aft, y right, z up (converted to body axes).
    Structural,
    /// x forward, y right, z down (written unchanged).
    Body,
}

#[derive(Debug, clap::Args)]
pub struct NastranArgs {
    /// SOL 103 listing with the real eigenvalue table and the eigenvectors.
    #[arg(long)]
    f06: PathBuf,
    /// OUTPUT4 file with the complex modal aerodynamic matrices QHH (SOL 145/146).
    #[arg(long)]
    op4: Option<PathBuf>,
    /// Name of the matrix in the OP4 file.
    #[arg(long, default_value = "QHH")]
    op4_name: String,
    /// A Mach number and its reduced frequencies (Nastran k = omega c / 2V), `M:k1,k2,...`;
    /// repeat for several Mach numbers, in the order of the QHH matrices (k fastest).
    #[arg(long)]
    mkaero: Vec<String>,
    /// Grid points kept as points (comma-separated IDs; default: every grid of the
    /// eigenvectors given a position by --grid-xyz). Each needs a position.
    #[arg(long, value_delimiter = ',')]
    grids: Vec<u64>,
    /// Position of a grid in the basic frame, `ID=x,y,z` (m); repeat.
    #[arg(long = "grid-xyz")]
    grid_xyz: Vec<String>,
    /// Reference chord c of the AERO/AEROS card (REFC), m: flexair's semichord b = c / 2.
    #[arg(long)]
    refc: Option<f64>,
    /// Number of leading rigid-body modes to drop (default: the leading modes below 0.1 Hz).
    #[arg(long)]
    rigid_modes: Option<usize>,
    /// Structural damping ratio of every mode (not in the F06).
    #[arg(long, default_value_t = 0.0)]
    damping: f64,
    /// Symmetry tag of every mode (not in the F06): symmetric or antisymmetric.
    #[arg(long, default_value = "symmetric")]
    symmetry: String,
    /// What Nastran's basic coordinate system is.
    #[arg(long, value_enum, default_value_t = Frame::Structural)]
    basic_frame: Frame,
    /// Model name (default: the F06 file's stem).
    #[arg(long)]
    name: Option<String>,
    /// The aircraft file to write (.toml).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: ImportArgs) -> Result<(), Error> {
    match args.what {
        ImportWhat::Nastran(a) => nastran(a),
    }
}

fn nastran(a: NastranArgs) -> Result<(), Error> {
    let modes = read_f06(&a.f06)?;
    let mut grid_positions = BTreeMap::new();
    for s in &a.grid_xyz {
        let (id, p) = parse_grid_xyz(s)?;
        if grid_positions.insert(id, p).is_some() {
            return Err(Error::InvalidArgument {
                what: "grid-xyz".into(),
                message: format!("grid {id} is given twice"),
            });
        }
    }
    let mkaero = a
        .mkaero
        .iter()
        .map(|s| parse_mkaero(s))
        .collect::<Result<Vec<_>, _>>()?;
    let name = a.name.clone().unwrap_or_else(|| {
        a.f06
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "nastran".into())
    });
    let req = NastranImport {
        modes,
        modes_source: a.f06.display().to_string(),
        grid_positions,
        positions_source: flexair_core::nastran::import::GIVEN_POSITIONS.into(),
        grids: a.grids,
        op4: a.op4,
        op4_name: a.op4_name,
        mkaero,
        refc: a.refc,
        rigid_modes: a.rigid_modes,
        damping: a.damping,
        symmetry: a.symmetry,
        basic_frame: match a.basic_frame {
            Frame::Structural => BasicFrame::Structural,
            Frame::Body => BasicFrame::Body,
        },
        name,
        out: a.out,
    };
    let s = import(&req)?;
    say!(
        "{}: {} mode(s) ({} rigid dropped), {} point(s){}",
        req.out.display(),
        s.modes,
        s.rigid_dropped,
        s.points,
        match &s.gaf {
            GafWritten::None => String::new(),
            GafWritten::Referenced => ", GAF referencing the OP4 file".to_string(),
            GafWritten::Inline(why) => format!(", GAF written inline ({why})"),
        }
    );
    Ok(())
}
