//! The `isodecal` binary: the command line over the library.

fn main() -> std::process::ExitCode {
    isodecal::cli::main_with_args(std::env::args().collect())
}
