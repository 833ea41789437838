//! The `dynmesh` command line: local runs (`run`, `convert`, `lab run`) and a
//! client of `dynmeshd` (`submit`, `lab submit`, `watch`, `cancel`, `ls`,
//! `fetch`).

mod local;
mod remote;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// dynmesh: analysis of time sequences of triangle meshes.
#[derive(Debug, Parser)]
#[command(name = "dynmesh", version)]
struct Cli {
    /// Address of dynmeshd.
    #[arg(
        long,
        global = true,
        env = "DYNMESH_ADDR",
        default_value = "http://127.0.0.1:50051"
    )]
    addr: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run an analysis locally, without a daemon (the spec's run_pynamic).
    Run(local::RunArgs),
    /// Convert a folder of .mat files to .obj / .tiff.
    Convert(local::ConvertArgs),
    /// Reeb graph tools.
    #[command(subcommand)]
    Reeb(local::ReebCommand),
    /// Print the lowest Laplace-Beltrami eigenvalues of a mesh as CSV.
    Spectrum(local::SpectrumArgs),
    /// Virtual lab: run active-surface experiments locally, or submit them to dynmeshd.
    #[command(subcommand)]
    Lab(local::LabCommand),
    /// Draw the figures of a result table again.
    #[command(subcommand)]
    Plot(local::PlotCommand),
    /// Submit an analysis to dynmeshd; prints the session id on the last line.
    Submit {
        /// The YAML config (its absolute path is sent; the daemon must see the same filesystem).
        #[arg(long)]
        config: PathBuf,
        /// The config holds one block of parameters per scene.
        #[arg(long)]
        batch: bool,
        /// Output root on the daemon's machine (default: Results/ beside path_str).
        #[arg(long)]
        out: Option<PathBuf>,
        /// A label for humans.
        #[arg(long)]
        label: Option<String>,
        /// Makes the submission idempotent.
        #[arg(long)]
        request_id: Option<String>,
    },
    /// Follow a session's events until it ends (exit 0 completed, 1 failed, 2 cancelled/interrupted).
    Watch {
        id: String,
        /// First event to show (0: from the beginning).
        #[arg(long, default_value_t = 0)]
        from_seq: u64,
        /// Also print every metric row in full.
        #[arg(long)]
        verbose: bool,
    },
    /// Ask a session to stop.
    Cancel { id: String },
    /// List sessions, newest first.
    Ls,
    /// Show one session.
    Get { id: String },
    /// Download every artifact of a session, keeping relative paths.
    Fetch {
        id: String,
        #[arg(long)]
        out: PathBuf,
    },
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging();
    let result = match cli.command {
        Command::Run(args) => local::run(&args),
        Command::Convert(args) => local::convert(&args),
        Command::Reeb(cmd) => local::reeb(&cmd),
        Command::Spectrum(args) => local::spectrum(&args),
        Command::Plot(cmd) => local::plot(&cmd),
        Command::Lab(cmd) if !cmd.needs_daemon() => local::lab(&cmd),
        remote_cmd => match tokio::runtime::Builder::new_multi_thread()
            .enable_all()
            .build()
        {
            Ok(rt) => rt.block_on(remote::dispatch(&cli.addr, remote_cmd)),
            Err(e) => Err(anyhow::anyhow!("cannot start the async runtime: {e}")),
        },
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("dynmesh: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
