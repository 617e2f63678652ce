//! The `pickcell` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use pickcell::cell::selfcheck::check_cell;
use pickcell::cell::summary::summary_text;
use pickcell::cell::{Cell, CellError};
use pickcell::config::EmbeddedResources;

mod cli;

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
        /// Also say whether this cell bundle is valid and current for the cell.
        #[arg(long)]
        bundle: Option<PathBuf>,
    },
    /// Run the offline stage for a cell (grasp validation, pickability statistics, ...) and
    /// write its cell bundle, keyed by the cell's digest.
    Precompute {
        /// A cell YAML file (the embedded default cell when none is given).
        #[arg(long)]
        config: Option<PathBuf>,
        /// The bundle to write (default: beside the cell file with the extension .bundle,
        /// or default_cell.bundle here for the embedded cell).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Random arrangements for the pickability statistics.
        #[arg(long, default_value_t = 500)]
        scenes: usize,
        /// Seed of the arrangements.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Print the embedded default cell file, a starting point for a cell of your own.
    DefaultConfig,
    /// The stable resting poses of a part mesh on a horizontal table (paper 5.1), most likely
    /// first: probability, stability margin, CoG height, resting face.
    StablePoses {
        /// STL or OBJ mesh of the part (a closed solid).
        mesh: PathBuf,
        /// Factor from mesh units to metres (0.001 for a mesh in millimetres).
        #[arg(long, default_value_t = 1.0)]
        scale: f64,
        /// Print JSON: for each pose its 4x4 `T_table_part` (row-major, metres), probability,
        /// margin and resting normal.
        #[arg(long)]
        json: bool,
        /// Also draw the poses side by side into this PNG (like the paper's Figure 5).
        #[arg(long)]
        png: Option<PathBuf>,
    },
    /// The cell's grasp plans, their validation (paper 5.4) and the pickability statistics
    /// of parts dropped at random on the light table, as the paper's Table IV.
    Grasps {
        /// A cell YAML file (the embedded default cell when none is given).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Random arrangements to analyse.
        #[arg(long, default_value_t = 500)]
        scenes: usize,
        /// Parts per arrangement.
        #[arg(long, default_value_t = 10)]
        parts: usize,
        /// Seed of the arrangements (printed with the results).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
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
            eprintln!("error: {}", error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each cause shown only when the message before it does not
/// already say it (most of our errors spell out their cause).
fn error_chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::CheckConfig { file, bundle } => check_config(file, bundle),
        Command::Precompute {
            config,
            out,
            scenes,
            seed,
        } => {
            let out =
                out.unwrap_or_else(|| cli::precompute::default_bundle_path(config.as_deref()));
            let cell = load(config).context("the cell could not be loaded")?;
            let mut params = pickcell::precompute::PrecomputeParams::default();
            params.drops.scenes = scenes;
            params.drops.seed = seed;
            cli::precompute::run(&cell, &params, &out)
        }
        Command::DefaultConfig => {
            print!("{}", EmbeddedResources::default_cell_text());
            Ok(ExitCode::SUCCESS)
        }
        Command::StablePoses {
            mesh,
            scale,
            json,
            png,
        } => stable_poses(&mesh, scale, json, png.as_deref()),
        Command::Grasps {
            config,
            scenes,
            parts,
            seed,
            json,
        } => {
            let cell = load(config).context("the cell could not be loaded")?;
            let params = pickcell::grasp::DropParams {
                scenes,
                parts_per_scene: parts,
                seed,
                ..Default::default()
            };
            cli::grasps::run(&cell, &params, json)
        }
    }
}

fn stable_poses(
    path: &std::path::Path,
    scale: f64,
    json: bool,
    png: Option<&std::path::Path>,
) -> anyhow::Result<ExitCode> {
    use pickcell::geometry::{StablePoseParams, load_mesh, mass_properties, stable_poses};
    let mesh = load_mesh(path, scale)?;
    let (lo, hi) = mesh.aabb();
    let size_m = (hi - lo).norm();
    if size_m > 1.0 {
        eprintln!(
            "warning: the part is {size_m:.1} m across; is the mesh in millimetres (--scale 0.001)?"
        );
    }
    let mass = mass_properties(&mesh, 1000.0)
        .with_context(|| format!("{}: mass properties", path.display()))?;
    let cog = mass.centre_of_gravity;
    let poses = stable_poses(&mesh, &cog, &StablePoseParams::default())
        .with_context(|| format!("{}: stable poses", path.display()))?;
    if let Some(out) = png {
        pickcell::pictures::stable_poses::draw_stable_poses(&mesh, &poses)
            .save(out)
            .with_context(|| format!("{}: cannot write the picture", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    if json {
        let rows: Vec<serde_json::Value> = poses
            .iter()
            .map(|p| {
                let m = p.t_table_part.to_homogeneous();
                serde_json::json!({
                    "T_table_part": (0..4).map(|i| (0..4).map(|j| m[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
                    "probability": p.probability,
                    "margin_m": p.margin_m,
                    "cog_height_m": p.cog_height_m,
                    "down_normal_part": [p.down_normal_part.x, p.down_normal_part.y, p.down_normal_part.z],
                })
            })
            .collect();
        let doc = serde_json::json!({
            "mesh": path.display().to_string(),
            "scale_to_m": scale,
            "centre_of_gravity_m": [cog.x, cog.y, cog.z],
            "poses": rows,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!(
            "{}: {} stable poses (centre of gravity at ({:.3}, {:.3}, {:.3}) mm)",
            path.display(),
            poses.len(),
            cog.x * 1e3,
            cog.y * 1e3,
            cog.z * 1e3
        );
        println!(
            "{:>3} {:>11} {:>10} {:>13}  resting face normal (part frame)",
            "#", "probability", "margin mm", "CoG height mm"
        );
        for (i, p) in poses.iter().enumerate() {
            let n = p.down_normal_part;
            println!(
                "{i:>3} {:>11.4} {:>10.3} {:>13.3}  ({:.3}, {:.3}, {:.3})",
                p.probability,
                p.margin_m * 1e3,
                p.cog_height_m * 1e3,
                n.x,
                n.y,
                n.z
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn load(file: Option<PathBuf>) -> Result<Cell, CellError> {
    match file {
        None => Cell::default_cell(),
        Some(path) => Cell::from_path(&path),
    }
}

fn check_config(file: Option<PathBuf>, bundle: Option<PathBuf>) -> anyhow::Result<ExitCode> {
    let cell = load(file).context("the cell could not be loaded")?;
    let report = check_cell(&cell).context("the cell's self-checks could not run")?;
    print!("{}", summary_text(&cell, &report));
    let bundle_ok = match bundle {
        Some(path) => cli::precompute::check(&cell, &path)?,
        None => true,
    };
    Ok(if report.problems.is_empty() && bundle_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
