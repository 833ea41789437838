//! Local commands that run the embedded engine without a daemon:
//! `dynmesh run` (the spec's `run_pynamic --config`), `dynmesh convert`
//! (the spec's `mat_file_converter`) and `dynmesh lab run`.

use std::path::PathBuf;
use std::process::ExitCode;

mod progress;

/// `dynmesh run --config FILE.yaml [--batch] [--out DIR]`
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The YAML config (the spec's format; `Data.path_str` resolves against the config's folder).
    #[arg(long)]
    pub config: PathBuf,
    /// The config holds one block of parameters per scene (the spec's `--batch`).
    #[arg(long)]
    pub batch: bool,
    /// Output root (default: `Results/` beside the `path_str` folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `dynmesh convert FOLDER [--out DIR]`
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Folder of `.mat` files: meshes become `.obj`, 3-D image arrays become multi-page `.tiff`.
    pub folder: PathBuf,
    /// Where the converted files go (default: the folder itself).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `dynmesh run`: exit 0 when every scene completed, 1 when a scene
/// failed, 130 when interrupted (Ctrl-C stops after the current frames and
/// keeps what was computed).
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let mut config = dynmesh_engine::RunConfig::from_file(&args.config, args.batch)?;
    if let Some(out) = &args.out {
        config.set_out_root(out.clone());
    }
    let cancel = dynmesh_engine::CancelToken::new();
    watch_ctrl_c(cancel.clone());
    let sink = progress::TerminalSink::new();
    let summary = dynmesh_engine::run(&config, &sink, &cancel)?;
    sink.finish();
    for scene in &summary.scenes {
        let status = match (&scene.error, scene.cancelled) {
            (_, true) => "cancelled".to_string(),
            (Some(e), _) => format!("FAILED: {e}"),
            (None, _) => "completed".to_string(),
        };
        eprintln!("{}: {status}", scene.name);
        for a in &scene.artifacts {
            eprintln!("  {}", summary.out_root.join(a).display());
        }
    }
    Ok(if summary.was_cancelled() {
        ExitCode::from(130)
    } else if summary.any_failed() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Cancels the run on the first Ctrl-C (a second one kills the process as usual).
fn watch_ctrl_c(cancel: dynmesh_engine::CancelToken) {
    std::thread::spawn(move || {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread().enable_io().build() else { return };
        rt.block_on(async {
            if tokio::signal::ctrl_c().await.is_ok() {
                eprintln!("interrupted: stopping after the current frames or step (Ctrl-C again to abort)");
                cancel.cancel();
                let _ = tokio::signal::ctrl_c().await;
                std::process::exit(130);
            }
        });
    });
}

/// Runs `dynmesh convert`: exit 0 when every file converted, 1 otherwise.
pub fn convert(args: &ConvertArgs) -> anyhow::Result<ExitCode> {
    let out = args.out.clone().unwrap_or_else(|| args.folder.clone());
    let summary = dynmesh_meshio::convert::convert_mat_folder(&args.folder, &out)?;
    for c in &summary.converted {
        eprintln!("{} -> {}", c.source.display(), c.output.display());
    }
    for f in &summary.failed {
        eprintln!("FAILED: {}", f.reason);
    }
    Ok(if summary.failed.is_empty() { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// `dynmesh lab …`
#[derive(Debug, clap::Subcommand)]
pub enum LabCommand {
    /// Run one experiment described in a YAML file (mesh, prepare, params,
    /// config, initial field, total_time, dt_max, save_every, exp_name,
    /// save_formats). Results go to
    /// `<root>/Experiment_<NNN>_<timestamp>/<exp_name>/`. Ctrl-C stops after
    /// the current step and saves what was computed (exit 130).
    Run {
        /// The experiment file.
        experiment: PathBuf,
        /// Root of the run folders (default: the file's `output_root`, else
        /// `Results/Virtual_lab` in the working directory).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Submit an experiment to dynmeshd: it runs as a daemon session on the
    /// daemon's queue (follow it with `dynmesh watch ID`, stop it with
    /// `dynmesh cancel ID`). Prints the session id on the last line.
    Submit {
        /// The experiment file (its absolute path is sent; the daemon must see the same filesystem).
        experiment: PathBuf,
        /// Root of the run folders on the daemon's machine (default: the
        /// file's `output_root`, relative to the file's folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// A label for humans.
        #[arg(long)]
        label: Option<String>,
        /// Makes the submission idempotent.
        #[arg(long)]
        request_id: Option<String>,
    },
}

impl LabCommand {
    /// True for the subcommands that talk to dynmeshd.
    pub fn needs_daemon(&self) -> bool {
        matches!(self, LabCommand::Submit { .. })
    }
}

/// Runs `dynmesh lab …`: exit 0 completed, 1 when the integration stopped
/// with a diagnostic, 130 when interrupted.
pub fn lab(cmd: &LabCommand) -> anyhow::Result<ExitCode> {
    let LabCommand::Run { experiment, out } = cmd else {
        anyhow::bail!("`dynmesh lab submit` is a daemon command");
    };
    let cfg = dynmesh_engine::ExperimentConfig::from_file(experiment)?;
    let cancel = dynmesh_engine::CancelToken::new();
    watch_ctrl_c(cancel.clone());
    let sink = progress::TerminalSink::new();
    let outcome = dynmesh_engine::run_experiment(&cfg, out.as_deref(), &sink, &cancel);
    sink.finish();
    let outcome = match outcome {
        Ok(o) => o,
        // a config error names the file and the key already
        Err(e @ dynmesh_engine::LabRunError::Config(_)) => return Err(e.into()),
        Err(e) => anyhow::bail!("{}: {e}", experiment.display()),
    };
    eprintln!("{}", outcome.exp_dir.display());
    Ok(if outcome.interrupted {
        eprintln!("interrupted at t = {:.6} after {} steps; results saved", outcome.time, outcome.steps);
        ExitCode::from(130)
    } else if let Some(f) = &outcome.failure {
        eprintln!("stopped: {f}");
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// `dynmesh reeb …`
#[derive(Debug, clap::Subcommand)]
pub enum ReebCommand {
    /// Time graph analysis and graph similarity of a folder of Reeb graphs
    /// (`Reeb_T*.json`, e.g. hand-edited ones in `Reeb_graph_manual_edit/`).
    Analyze {
        /// Folder of node-link JSON graphs, in natural order of their names.
        dir: PathBuf,
        /// Where the CSVs and plots go (default: the folder itself).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Graph similarity metrics ('all' or names separated by commas).
        #[arg(long, default_value = "all")]
        metrics: String,
    },
}

/// `dynmesh plot …`
#[derive(Debug, clap::Subcommand)]
pub enum PlotCommand {
    /// The figures of a `global_physical_metrics.csv` (Physical_fields), written
    /// to `Plots/` beside it (the spec's `plot_global_physical_metrics`).
    Physical {
        /// The CSV file.
        csv: PathBuf,
    },
}

/// Runs `dynmesh plot physical CSV`.
pub fn plot(cmd: &PlotCommand) -> anyhow::Result<ExitCode> {
    let PlotCommand::Physical { csv } = cmd;
    let files = dynmesh_fields::plot_global_physical_metrics(csv)?;
    for f in files {
        eprintln!("{}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs `dynmesh reeb analyze`.
pub fn reeb(cmd: &ReebCommand) -> anyhow::Result<ExitCode> {
    let ReebCommand::Analyze { dir, out, metrics } = cmd;
    let out = out.clone().unwrap_or_else(|| dir.clone());
    let metrics: Vec<dynmesh_graph::GraphMetric> = if metrics.trim() == "all" {
        dynmesh_graph::GraphMetric::ALL.to_vec()
    } else {
        metrics
            .split(',')
            .map(|m| {
                dynmesh_graph::GraphMetric::from_name(m.trim()).ok_or_else(|| {
                    let names: Vec<&str> = dynmesh_graph::GraphMetric::ALL.iter().map(|m| m.name()).collect();
                    anyhow::anyhow!("--metrics: unknown graph metric '{}' (known: {})", m.trim(), names.join(", "))
                })
            })
            .collect::<anyhow::Result<_>>()?
    };
    let graphs = dynmesh_engine::graph_stage::load_graphs(dir).map_err(anyhow::Error::msg)?;
    let (files, _) = dynmesh_engine::graph_stage::write_time_analysis(&graphs, &out).map_err(anyhow::Error::msg)?;
    for f in files {
        eprintln!("{}", out.join(f).display());
    }
    if graphs.len() >= 2 {
        let (files, _) = dynmesh_engine::graph_stage::write_similarity(&graphs, &metrics, &out).map_err(anyhow::Error::msg)?;
        for f in files {
            eprintln!("{}", out.join(f).display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `dynmesh spectrum FILE -k N`
#[derive(Debug, clap::Args)]
pub struct SpectrumArgs {
    /// A mesh file.
    pub file: PathBuf,
    /// Number of eigenpairs.
    #[arg(short, long, default_value_t = 100)]
    pub k: usize,
}

/// Runs `dynmesh spectrum`: one line per eigenpair, `index,eigenvalue,relative_residual`,
/// for −Wφ = λMφ (cotangent stiffness W, barycentric lumped mass M), ascending.
pub fn spectrum(args: &SpectrumArgs) -> anyhow::Result<ExitCode> {
    let mesh = dynmesh_meshio::read_mesh(&args.file)?;
    let pairs = dynmesh_spectral::eigenpairs(&mesh, args.k, &dynmesh_spectral::EigenOptions::default())
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.file.display()))?;
    let mut out = String::from("index,eigenvalue,relative_residual\n");
    for (i, (v, r)) in pairs.values.iter().zip(&pairs.residuals).enumerate() {
        out.push_str(&format!("{i},{v:?},{r:e}\n"));
    }
    print!("{out}");
    Ok(ExitCode::SUCCESS)
}
