//! Reading Nastran results: the text of an F06 listing ([`f06`]). Parsers only: the caller
//! reads the files (the `flexair import nastran` command, flexair-cli).

pub mod f06;
