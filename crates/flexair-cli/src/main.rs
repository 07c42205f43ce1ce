//! The `flexair` binary: the command line of the `flexair_cli` library.

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(flexair_cli::run(std::env::args_os()))
}
