//! `isodecal bench`: stage timings on the built-in and shared models, as JSON.

use clap::Args;

use super::Failure;

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Repetitions per case (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
}

/// Runs the benchmark.
pub fn run(_args: &BenchArgs) -> Result<(), Failure> {
    Err(Failure { status: 1, message: "bench: not built yet".into() })
}
