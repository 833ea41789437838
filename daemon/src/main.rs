//! `dynmeshd --listen 127.0.0.1:50051 --data-dir DIR [--allow-root DIR]... [--log-format text|json]`

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, ValueEnum};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum LogFormat {
    Text,
    Json,
}

/// The dynmesh daemon: analysis sessions over gRPC.
#[derive(Debug, Parser)]
#[command(name = "dynmeshd", version)]
struct Args {
    /// Address to listen on; port 0 picks a free port (the bound address is printed).
    #[arg(long, default_value = "127.0.0.1:50051", env = "DYNMESHD_LISTEN")]
    listen: SocketAddr,
    /// Folder of the session store (`dynmesh.redb`).
    #[arg(long, env = "DYNMESHD_DATA_DIR")]
    data_dir: PathBuf,
    /// A folder under which clients may name configs, data and outputs (repeatable; default: the working directory).
    #[arg(long = "allow-root")]
    allow_roots: Vec<PathBuf>,
    /// Log output format (stderr; filter with RUST_LOG).
    #[arg(long, value_enum, default_value = "text")]
    log_format: LogFormat,
    /// How many sessions run at the same time.
    #[arg(long, default_value_t = 2)]
    max_concurrent_runs: usize,
    /// Seconds shutdown waits for running sessions to stop.
    #[arg(long, default_value_t = 30)]
    shutdown_grace_s: u64,
}

fn init_logging(format: LogFormat) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    match format {
        LogFormat::Text => builder.init(),
        LogFormat::Json => builder.json().init(),
    }
}

async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        match (
            signal(SignalKind::interrupt()),
            signal(SignalKind::terminate()),
        ) {
            (Ok(mut int), Ok(mut term)) => {
                tokio::select! {
                    _ = int.recv() => tracing::info!("SIGINT received"),
                    _ = term.recv() => tracing::info!("SIGTERM received"),
                }
            }
            _ => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

async fn run(args: Args) -> anyhow::Result<()> {
    let mut config = dynmeshd::DaemonConfig::new(args.listen, args.data_dir.clone());
    config.allow_roots = args.allow_roots;
    config.max_concurrent_runs = args.max_concurrent_runs;
    config.shutdown_grace = Duration::from_secs(args.shutdown_grace_s);
    let daemon = dynmeshd::Daemon::bind(config)
        .await
        .with_context(|| format!("starting dynmeshd (data dir {})", args.data_dir.display()))?;
    // The tests and scripts wait for exactly this line.
    eprintln!("dynmeshd listening on {}", daemon.local_addr());
    daemon.serve(shutdown_signal()).await.context("serving")?;
    tracing::info!("stopped");
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    init_logging(args.log_format);
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("dynmeshd: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let res = rt.block_on(run(args));
    // do not wait for blocking threads that are still finishing a frame
    rt.shutdown_timeout(Duration::from_secs(2));
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dynmeshd: {e:#}");
            ExitCode::FAILURE
        }
    }
}
