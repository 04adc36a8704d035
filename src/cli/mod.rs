//! The command line (SPEC "Command line"): `export` of a project or of one decal given by flags,
//! `bench`, and `generate-assets`. Exit status 0 success, 2 bad input, 1 anything else.

mod bench;
mod bench_car;
mod bench_channels;
mod bench_figures;
mod bench_vector;
mod export_cmd;
#[cfg(feature = "gui")]
mod render_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use export_cmd::ExportArgs;

/// isodecal: decals that look undistorted from a chosen view.
#[derive(Debug, Parser)]
#[command(name = "isodecal", version, about)]
pub struct Cli {
    /// What to do; with none, the editor opens on the built-in default project.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the editor on a project (the built-in default when none is given).
    #[cfg(feature = "gui")]
    Edit {
        /// The project file.
        project: Option<std::path::PathBuf>,
    },
    /// Export every decal of a project, or one decal given by flags.
    Export(Box<ExportArgs>),
    /// Time every stage on the built-in models and print JSON.
    Bench(bench::BenchArgs),
    /// Render a project through the editor's renderer, offscreen.
    #[cfg(feature = "gui")]
    Render(render_cmd::RenderArgs),
    /// Regenerate the built-in assets (assets/, projects/wineglass.ron) from their sources.
    GenerateAssets {
        /// The repository root to write into.
        #[arg(long, default_value = ".")]
        root: std::path::PathBuf,
    },
}

/// A failure with its exit status.
#[derive(Debug)]
pub struct Failure {
    /// 2 for bad input, 1 otherwise.
    pub status: u8,
    /// One line.
    pub message: String,
}

impl From<crate::engine::Error> for Failure {
    fn from(e: crate::engine::Error) -> Self {
        let hint = match e {
            crate::engine::Error::OverBudget { .. } => " (--max-memory sets the budget)",
            _ => "",
        };
        Self {
            status: if e.is_bad_input() { 2 } else { 1 },
            message: format!("{e}{hint}"),
        }
    }
}

#[cfg(feature = "gui")]
fn edit(project: Option<std::path::PathBuf>) -> Result<(), Failure> {
    let path = project.unwrap_or_else(export_cmd::default_project_path);
    crate::app::run(path).map_err(|e| Failure {
        status: 1,
        message: format!("{e} (without a display, `isodecal export projects/wineglass.ron --out out` exports the default project)"),
    })
}

/// Ctrl-C or SIGTERM: while an export writes its files, they are rolled back first (the folder
/// stays as it was); at any other moment nothing is half-written, and the process ends at once.
fn install_interrupt_handler() {
    let installed = ctrlc::set_handler(|| {
        if crate::storage::writing() {
            crate::storage::request_stop();
        } else {
            std::process::exit(130);
        }
    });
    // Without a handler (one was set already) the default stays: the writes are still atomic
    // file by file.
    installed.ok();
}

/// Runs the command line; prints errors as one line on stderr.
pub fn main_with_args(args: Vec<String>) -> ExitCode {
    let cli = match Cli::try_parse_from(&args) {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let text = e.to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("invalid arguments");
            eprintln!("{line}");
            return ExitCode::from(2);
        }
        Err(e) => {
            e.print().ok();
            return ExitCode::SUCCESS;
        }
    };
    install_interrupt_handler();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) if crate::storage::stop_requested() => {
            eprintln!("error: interrupted; nothing was written");
            ExitCode::from(130)
        }
        Err(f) => {
            eprintln!("error: {}", f.message.replace('\n', " "));
            ExitCode::from(f.status)
        }
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        #[cfg(feature = "gui")]
        None => edit(None),
        #[cfg(not(feature = "gui"))]
        None => export_cmd::export_default(),
        #[cfg(feature = "gui")]
        Some(Command::Edit { project }) => edit(project),
        Some(Command::Export(args)) => export_cmd::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        #[cfg(feature = "gui")]
        Some(Command::Render(args)) => render_cmd::run(&args),
        Some(Command::GenerateAssets { root }) => {
            let written = crate::assets_gen::generate(&root)
                .map_err(|message| Failure { status: 1, message })?;
            for w in written {
                println!("wrote {}", root.join(w).display());
            }
            Ok(())
        }
    }
}
