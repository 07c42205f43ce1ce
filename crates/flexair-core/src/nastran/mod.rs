//! Reading Nastran results: the text of an F06 listing ([`f06`]) and the import of SOL 103
//! modes and SOL 145/146 QHH matrices into a clamped aircraft file ([`import`], used by
//! `flexair import nastran` and `flexair.nastran.from_nastran`).

pub mod f06;
pub mod import;
