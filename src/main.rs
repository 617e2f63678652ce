//! The `pickcell` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use pickcell::cell::selfcheck::check_cell;
use pickcell::cell::summary::summary_text;
use pickcell::cell::{Cell, CellError};
use pickcell::config::EmbeddedResources;

#[derive(Parser)]
#[command(
    name = "pickcell",
    version,
    about = "Cell controller for vision-guided pick-and-place on a vibratory light table"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a cell file (the embedded default cell when none is given), run its
    /// self-checks and print a summary of the cell. Exits 1 when anything is wrong.
    CheckConfig {
        /// A cell YAML file; its relative paths are resolved against its directory.
        file: Option<PathBuf>,
    },
    /// Print the embedded default cell file, a starting point for a cell of your own.
    DefaultConfig,
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::CheckConfig { file } => check_config(file),
        Command::DefaultConfig => {
            print!("{}", EmbeddedResources::default_cell_text());
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn load(file: Option<PathBuf>) -> Result<Cell, CellError> {
    match file {
        None => Cell::default_cell(),
        Some(path) => Cell::from_path(&path),
    }
}

fn check_config(file: Option<PathBuf>) -> anyhow::Result<ExitCode> {
    let cell = load(file).context("the cell could not be loaded")?;
    let report = check_cell(&cell).context("the cell's self-checks could not run")?;
    print!("{}", summary_text(&cell, &report));
    Ok(if report.problems.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
