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
    /// Build the reference database of silhouettes (paper 5.2) for a cell's part: every stable
    /// pose over the cell's `reference_db` grid of positions and yaws, seen from the image
    /// capture pose. Prints progress, then a summary: poses, entries, bytes, build time, the
    /// localisation features of each pose.
    ReferenceDb {
        /// A cell YAML file (the embedded default cell when none is given).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Also draw a contact sheet of the silhouettes into this PNG.
        #[arg(long)]
        sheet: Option<PathBuf>,
        /// Instead of building, measure how the silhouette changes with the position and yaw
        /// steps, the nearest-entry deviation of the cell's grid, and how far apart the poses
        /// are (how the default steps were chosen).
        #[arg(long)]
        study: bool,
        /// Random poses per measurement of the study.
        #[arg(long, default_value_t = 40)]
        samples: usize,
        /// With --study: only the nearest-entry deviation of the cell's grid (to compare
        /// grids quickly).
        #[arg(long)]
        nearest_only: bool,
    },
    /// Perceive one camera image (PNG or PGM, 8-bit grey): find the markers, identify and
    /// localise the parts, and list every object with its class and the reason it was not
    /// identified (paper 6.1). Needs the cell's bundle (`pickcell precompute`).
    Perceive {
        /// The image file.
        image: PathBuf,
        /// A cell YAML file (the embedded default cell when none is given).
        #[arg(long)]
        config: Option<PathBuf>,
        /// The cell bundle (default: beside the cell file, or default_cell.bundle here).
        #[arg(long)]
        bundle: Option<PathBuf>,
        /// Print JSON: the markers, the homography and the objects, each with `class`,
        /// `stable_pose`, `T_base_part` (4x4 row-major, metres) and `reason`.
        #[arg(long)]
        json: bool,
        /// Write an annotated picture of the result (like the paper's Figure 7) here.
        #[arg(long)]
        debug: Option<PathBuf>,
    },
    /// Score perception against the simulated light table's ground truth over many seeded
    /// images: false identifications, recall over settled parts, localisation errors, and
    /// the paper's Table IV rows for the vision stage.
    EvaluateVision {
        /// Images to simulate and perceive.
        #[arg(long, default_value_t = 500)]
        images: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Parts per image.
        #[arg(long, default_value_t = 10)]
        parts: usize,
        /// Worker threads (each renders and perceives whole images).
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// A cell YAML file (the embedded default cell when none is given).
        #[arg(long)]
        config: Option<PathBuf>,
        /// The cell bundle (default: beside the cell file, or default_cell.bundle here).
        #[arg(long)]
        bundle: Option<PathBuf>,
        /// Write every image's score and the summary as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Draw the outcomes and the localisation error histograms as SVG here.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Write debug pictures of the first --debug-count images (and of any image with a
        /// false identification) into this directory.
        #[arg(long)]
        debug_dir: Option<PathBuf>,
        #[arg(long, default_value_t = 5)]
        debug_count: usize,
    },
    /// Simulated light-table images with ground truth: parts settled, touching, stacked,
    /// leaning on the walls or not settled, under mount error, uneven backlight, blur and
    /// noise. Writes DIR/sim_NNNN.png (8-bit grey) and DIR/sim_NNNN.json beside each.
    SimImages {
        /// Images to write.
        #[arg(long, default_value_t = 10)]
        count: usize,
        /// Seed; image i of a seed is the same whatever the count.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Index of the first image (to write again one that `evaluate-vision` reported).
        #[arg(long, default_value_t = 0)]
        first: u64,
        /// Output directory (created when missing).
        #[arg(long)]
        out: PathBuf,
        /// A cell YAML file (the embedded default cell when none is given).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Parts per image.
        #[arg(long, default_value_t = 10)]
        parts: usize,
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
        Command::ReferenceDb {
            config,
            sheet,
            study,
            samples,
            nearest_only,
        } => reference_db(config, sheet.as_deref(), study, samples, nearest_only),
        Command::Perceive {
            image,
            config,
            bundle,
            json,
            debug,
        } => {
            let bundle =
                bundle.unwrap_or_else(|| cli::precompute::default_bundle_path(config.as_deref()));
            let cell = load(config).context("the cell could not be loaded")?;
            cli::perceive::run(&cell, &bundle, &image, json, debug.as_deref())
        }
        Command::EvaluateVision {
            images,
            seed,
            parts,
            threads,
            config,
            bundle,
            json,
            plot,
            debug_dir,
            debug_count,
        } => {
            let bundle =
                bundle.unwrap_or_else(|| cli::precompute::default_bundle_path(config.as_deref()));
            let cell = load(config).context("the cell could not be loaded")?;
            let args = cli::evaluate_vision::EvalArgs {
                images,
                seed,
                parts,
                threads,
                json: json.as_deref(),
                plot: plot.as_deref(),
                debug_dir: debug_dir.as_deref(),
                debug_count,
            };
            cli::evaluate_vision::run(&cell, &bundle, &args)
        }
        Command::SimImages {
            count,
            seed,
            first,
            out,
            config,
            parts,
        } => {
            let cell = load(config).context("the cell could not be loaded")?;
            let params = pickcell::sim::light_table::SimParams {
                parts,
                ..Default::default()
            };
            cli::sim_images::run(&cell, params, first..first + count as u64, seed, &out)
        }
    }
}

fn reference_db(
    config: Option<PathBuf>,
    sheet: Option<&std::path::Path>,
    study: bool,
    samples: usize,
    nearest_only: bool,
) -> anyhow::Result<ExitCode> {
    use pickcell::vision::reference::ReferenceDb;
    let cell = load(config).context("the cell could not be loaded")?;
    if study {
        reference_study(&cell, samples, nearest_only)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut shown = 0;
    let db = ReferenceDb::for_cell(&cell, |done, total| {
        // about every 5%, and the end
        let pct = done * 100 / total.max(1);
        if pct >= shown + 5 || done == total {
            shown = pct;
            eprintln!("reference-db: {done}/{total} entries ({pct}%)");
        }
    })
    .context("the reference database could not be built")?;
    print!("{}", reference_summary(&cell.file.name, &db));
    if let Some(out) = sheet {
        pickcell::pictures::reference_sheet::draw_reference_sheet(&db)
            .save(out)
            .with_context(|| format!("{}: cannot write the picture", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn reference_summary(name: &str, db: &pickcell::vision::reference::ReferenceDb) -> String {
    use std::fmt::Write;
    let g = &db.grid;
    let step = |v: &[f64]| if v.len() > 1 { v[1] - v[0] } else { 0.0 };
    let mut s = String::new();
    let bytes = db.heap_bytes();
    let empty = db
        .entries
        .iter()
        .filter(|e| e.silhouette.area_px == 0)
        .count();
    let cut = db
        .entries
        .iter()
        .filter(|e| e.silhouette.touches_border)
        .count();
    let _ = writeln!(s, "reference database of `{name}`");
    let _ = writeln!(
        s,
        "grid: {} x {} positions {:.1} mm apart, {} yaws {:.3} deg apart, {:.1} mm from the walls",
        g.xs_m.len(),
        g.ys_m.len(),
        step(&g.xs_m).max(step(&g.ys_m)) * 1e3,
        g.yaws_rad.len(),
        step(&g.yaws_rad).to_degrees(),
        db.spec.wall_margin_mm
    );
    let _ = writeln!(
        s,
        "poses: {}, entries: {} ({empty} empty, {cut} touching the image border)",
        db.poses.len(),
        db.entries.len()
    );
    let _ = writeln!(s, "bytes: {bytes} ({:.1} MiB)", bytes as f64 / 1048576.0);
    let _ = writeln!(s, "build time: {:.2} s", db.build_s);
    let _ = writeln!(
        s,
        "lookup tolerance: centre {:.1} px, box {:.1} px",
        db.tolerance.centre_px, db.tolerance.box_px
    );
    let _ = writeln!(s, "features per pose (part frame, mm):");
    for (i, p) in db.poses.iter().enumerate() {
        let f = &p.features;
        let a = &f.axis;
        let _ = writeln!(
            s,
            "  #{i} p={:.3}: area {:.1} mm2, {} hole(s); axis ({:+.3}, {:+.3}, {:+.3}) elongation {:.2} sign {:?}",
            p.probability,
            f.area_m2 * 1e6,
            f.holes.len(),
            a.direction_part[0],
            a.direction_part[1],
            a.direction_part[2],
            a.elongation,
            a.sign
        );
        for h in &f.holes {
            let c = h.centre_part_m.map(|v| v * 1e3);
            let _ = writeln!(
                s,
                "      hole r {:.3} at ({:.3}, {:.3}, {:.3}), rim {:.3} above the table, roundness {:.3}",
                h.radius_m * 1e3,
                c[0],
                c[1],
                c[2],
                h.height_m * 1e3,
                h.roundness
            );
        }
    }
    s
}

fn reference_study(cell: &Cell, samples: usize, nearest_only: bool) -> anyhow::Result<()> {
    use pickcell::vision::PinholeCamera;
    use pickcell::vision::reference::study::{
        Stats, nearest_entry_deviation, neighbour_deviation, pose_separation,
    };
    use pickcell::vision::reference::{Grid, cell_inputs, cell_stable_poses};
    use pickcell::vision::render::Renderer;
    let poses = cell_stable_poses(cell)?;
    let renderer = Renderer::new(&PinholeCamera::from_spec(&cell.file.camera));
    let inputs = cell_inputs(cell, &renderer, &poses);
    let spec = &cell.file.reference_db;
    let grid = Grid::new(spec, cell.file.light_table.inner_size_mm)?;
    let worst = |v: &[Stats]| {
        let (mean, mut p95, mut max) = (
            v.iter().map(|s| s.mean).sum::<f64>() / v.len().max(1) as f64,
            (0.0, 0),
            (0.0, 0),
        );
        for (i, s) in v.iter().enumerate() {
            if s.p95 > p95.0 {
                p95 = (s.p95, i);
            }
            if s.max > max.0 {
                max = (s.max, i);
            }
        }
        format!(
            "{:>6.2}% {:>6.2}% (#{}) {:>6.2}% (#{})",
            100.0 * mean,
            100.0 * p95.0,
            p95.1,
            100.0 * max.0,
            max.1
        )
    };
    println!(
        "{} stable poses, {samples} random poses each; deviation = XOR / area after aligning centroids",
        poses.len()
    );
    let near = nearest_entry_deviation(&inputs, &grid, samples);
    if nearest_only {
        println!(
            "nearest entry of the cell's grid ({} mm, {} deg): {}",
            spec.position_step_mm,
            spec.yaw_step_deg,
            worst(&near)
        );
        for (i, n) in near.iter().enumerate() {
            println!(
                "  #{i} mean {:.2}% p95 {:.2}% max {:.2}%",
                100.0 * n.mean,
                100.0 * n.p95,
                100.0 * n.max
            );
        }
        return Ok(());
    }
    println!(
        "{:<24} {:>7} {:>12} {:>12}",
        "neighbour step", "mean", "p95 (pose)", "max (pose)"
    );
    for mm in [0.125, 0.25, 2.5, 5.0, 10.0, 20.0, 40.0, 80.0] {
        let v = neighbour_deviation(&inputs, &grid, mm * 1e-3, 0.0, samples);
        println!("{:<24} {}", format!("position {mm} mm"), worst(&v));
    }
    for deg in [0.25, 0.5, 1.0, 2.0, 4.0, 8.0] {
        let v = neighbour_deviation(&inputs, &grid, 0.0, f64::to_radians(deg), samples);
        println!("{:<24} {}", format!("yaw {deg} deg"), worst(&v));
    }
    println!(
        "nearest entry of the cell's grid ({} mm, {} deg):",
        spec.position_step_mm, spec.yaw_step_deg
    );
    let sep = pose_separation(&inputs, &grid, 0.5f64.to_radians(), samples.div_ceil(4));
    println!(
        "{:>5} {:>24} {:>36}",
        "pose", "nearest entry mean/p95/max", "separation from other poses min/mean (closest)"
    );
    for (i, (n, (s, o))) in near.iter().zip(&sep).enumerate() {
        println!(
            "{:>5} {:>7.2}% {:>6.2}% {:>6.2}%   {:>7.2}% {:>7.2}% (#{})",
            format!("#{i}"),
            100.0 * n.mean,
            100.0 * n.p95,
            100.0 * n.max,
            100.0 * s.min,
            100.0 * s.mean,
            o.map_or("-".to_string(), |o| o.to_string())
        );
    }
    Ok(())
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
