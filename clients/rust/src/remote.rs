//! The daemon-facing subcommands of `dynmesh`.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use dynmesh_client::v1::{Session, SessionEvent, SessionKind, SessionState, session_event::Payload};
use dynmesh_client::{ClientError, CreateOptions, DynmeshClient, ExperimentOptions, final_state};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use crate::Command;
use crate::local::LabCommand;

pub async fn dispatch(addr: &str, cmd: Command) -> anyhow::Result<ExitCode> {
    let client = DynmeshClient::connect(addr).await?;
    match cmd {
        Command::Submit {
            config,
            batch,
            out,
            label,
            request_id,
        } => {
            let config = std::fs::canonicalize(&config)
                .with_context(|| format!("config {}", config.display()))?;
            let out_dir = match out {
                Some(o) => Some(
                    std::path::absolute(&o).with_context(|| format!("--out {}", o.display()))?,
                ),
                None => None,
            };
            let opts = CreateOptions {
                batch,
                out_dir,
                label,
                request_id,
            };
            let s = client.create_analysis_from_path(&config, &opts).await?;
            println!(
                "submitted {} ({}), output in {}",
                config.display(),
                state_name(s.state()),
                s.out_dir
            );
            println!("{}", s.id);
            Ok(ExitCode::SUCCESS)
        }
        Command::Lab(LabCommand::Submit {
            experiment,
            out,
            label,
            request_id,
        }) => {
            let experiment = std::fs::canonicalize(&experiment)
                .with_context(|| format!("experiment {}", experiment.display()))?;
            let out_dir = match out {
                Some(o) => Some(
                    std::path::absolute(&o).with_context(|| format!("--out {}", o.display()))?,
                ),
                None => None,
            };
            let opts = ExperimentOptions {
                out_dir,
                label,
                request_id,
            };
            let s = client
                .create_experiment_from_path(&experiment, &opts)
                .await?;
            println!(
                "submitted experiment {} ({}), run folders in {}",
                experiment.display(),
                state_name(s.state()),
                s.out_dir
            );
            println!("{}", s.id);
            Ok(ExitCode::SUCCESS)
        }
        Command::Watch {
            id,
            from_seq,
            verbose,
        } => watch(&client, &id, from_seq, verbose).await,
        Command::Cancel { id } => {
            let s = client.cancel(&id).await?;
            println!("cancel requested for {} ({})", s.id, state_name(s.state()));
            Ok(ExitCode::SUCCESS)
        }
        Command::Ls => {
            let sessions = client.list().await?;
            print_table(&sessions);
            Ok(ExitCode::SUCCESS)
        }
        Command::Get { id } => {
            let s = client.get(&id).await?;
            print_session(&s);
            Ok(ExitCode::SUCCESS)
        }
        Command::Fetch { id, out } => {
            let files = client.fetch_all(&id, &out).await?;
            for f in &files {
                println!("{}", f.display());
            }
            println!("fetched {} file(s) to {}", files.len(), out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Run(_) | Command::Convert(_) | Command::Reeb(_) | Command::Spectrum(_) | Command::Plot(_) | Command::Lab(LabCommand::Run { .. }) => {
            anyhow::bail!("not a daemon command")
        }
    }
}

/// SESSION_STATE_COMPLETED → COMPLETED
pub fn state_name(s: SessionState) -> &'static str {
    let n = s.as_str_name();
    n.strip_prefix("SESSION_STATE_").unwrap_or(n)
}

/// SESSION_KIND_EXPERIMENT → experiment
fn kind_name(k: SessionKind) -> String {
    let n = k.as_str_name();
    n.strip_prefix("SESSION_KIND_").unwrap_or(n).to_ascii_lowercase()
}

fn exit_for(state: SessionState) -> ExitCode {
    match state {
        SessionState::Completed => ExitCode::SUCCESS,
        SessionState::Cancelled | SessionState::Interrupted => ExitCode::from(2),
        _ => ExitCode::FAILURE,
    }
}

/// Prints events, on a terminal progress bars per scene.
struct Printer {
    bars: Option<(MultiProgress, HashMap<String, ProgressBar>)>,
    verbose: bool,
}

impl Printer {
    fn new(verbose: bool) -> Self {
        let bars = std::io::stdout()
            .is_terminal()
            .then(|| (MultiProgress::new(), HashMap::new()));
        Self { bars, verbose }
    }

    fn line(&self, s: String) {
        match &self.bars {
            Some((mp, _)) => {
                let _ = mp.println(s);
            }
            None => println!("{s}"),
        }
    }

    fn event(&mut self, ev: &SessionEvent) {
        let Some(p) = &ev.payload else { return };
        match p {
            Payload::State(s) => {
                self.line(format!("state {}: {}", state_name(s.state()), s.message))
            }
            Payload::Progress(pr) => {
                if let Some((mp, bars)) = &mut self.bars {
                    let key = format!("{}/{}", pr.scene, pr.stage);
                    let bar = bars.entry(key.clone()).or_insert_with(|| {
                        let b = mp.add(ProgressBar::new(pr.total));
                        if let Ok(style) = ProgressStyle::with_template(
                            "{prefix:>28} [{bar:30}] {pos}/{len} {msg}",
                        ) {
                            b.set_style(style.progress_chars("=> "));
                        }
                        b.set_prefix(key);
                        b
                    });
                    bar.set_length(pr.total);
                    bar.set_position(pr.done);
                    if pr.eta_seconds >= 0.0 {
                        bar.set_message(format!("eta {:.0}s", pr.eta_seconds));
                    }
                    if pr.total > 0 && pr.done >= pr.total {
                        bar.finish_with_message("done");
                    }
                } else {
                    let eta = if pr.eta_seconds >= 0.0 {
                        format!(" eta {:.1}s", pr.eta_seconds)
                    } else {
                        String::new()
                    };
                    println!(
                        "progress {} {} {}/{}{eta}",
                        pr.scene, pr.stage, pr.done, pr.total
                    );
                }
            }
            Payload::MetricRow(r) => {
                let n = if self.verbose { r.columns.len() } else { 3 };
                let shown: Vec<String> = r
                    .columns
                    .iter()
                    .zip(&r.values)
                    .take(n)
                    .map(|(c, v)| format!("{c}={v:.6}"))
                    .collect();
                let more = r.columns.len().saturating_sub(n);
                let more = if more > 0 {
                    format!(" (+{more} more)")
                } else {
                    String::new()
                };
                self.line(format!(
                    "row {} {} #{} {}: {}{more}",
                    r.scene,
                    r.table,
                    r.frame_index,
                    r.frame,
                    shown.join(" ")
                ));
            }
            Payload::Log(l) => {
                let scene = if l.scene.is_empty() {
                    String::new()
                } else {
                    format!(" {}:", l.scene)
                };
                self.line(format!("[{}]{scene} {}", l.level, l.message));
            }
            Payload::Artifact(a) => {
                self.line(format!("artifact {} ({} bytes)", a.path, a.size_bytes))
            }
        }
    }

    fn finish(&mut self) {
        if let Some((_, bars)) = &mut self.bars {
            for b in bars.values() {
                if !b.is_finished() {
                    b.abandon();
                }
            }
        }
    }
}

async fn watch(
    client: &DynmeshClient,
    id: &str,
    from_seq: u64,
    verbose: bool,
) -> anyhow::Result<ExitCode> {
    let mut printer = Printer::new(verbose);
    let mut next = from_seq;
    let mut retries = 0;
    loop {
        let mut stream = match client.watch(id, next).await {
            Ok(s) => s,
            Err(e) if is_transient(&e) && retries < 5 => {
                retries += 1;
                tokio::time::sleep(Duration::from_secs(1)).await;
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        loop {
            match stream.next().await {
                Some(Ok(ev)) => {
                    retries = 0;
                    next = ev.seq + 1;
                    printer.event(&ev);
                    if let Some(state) = final_state(&ev) {
                        printer.finish();
                        return Ok(exit_for(state));
                    }
                }
                Some(Err(e)) if is_transient(&e) && retries < 5 => {
                    retries += 1;
                    tracing::warn!("watch interrupted ({e}); reconnecting from event {next}");
                    tokio::time::sleep(Duration::from_secs(1)).await;
                    break;
                }
                Some(Err(e)) => {
                    printer.finish();
                    return Err(e.into());
                }
                None => {
                    // closed without a final event (e.g. watch of an old session
                    // whose log predates its end): ask for the state
                    printer.finish();
                    let s = client.get(id).await?;
                    if s.state().is_terminal() {
                        return Ok(exit_for(s.state()));
                    }
                    anyhow::bail!(
                        "the daemon closed the event stream of {id} while it is {}",
                        state_name(s.state())
                    );
                }
            }
        }
    }
}

fn is_transient(e: &ClientError) -> bool {
    matches!(
        e.code(),
        Some(tonic::Code::Unavailable | tonic::Code::Unknown)
    )
}

/// 2025-01-31 12:34:56 (UTC) from milliseconds since the epoch.
pub fn format_utc(ms: i64) -> String {
    let secs = ms.div_euclid(1000);
    let days = secs.div_euclid(86_400);
    let sod = secs.rem_euclid(86_400);
    // Howard Hinnant's civil_from_days
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        sod / 3600,
        sod % 3600 / 60,
        sod % 60
    )
}

fn scenes_summary(s: &Session) -> String {
    if s.scenes.is_empty() {
        return "-".into();
    }
    let done = s.scenes.iter().filter(|x| x.status == "completed").count();
    let failed = s.scenes.iter().filter(|x| x.status == "failed").count();
    let mut out = format!("{done}/{} done", s.scenes.len());
    if failed > 0 {
        out.push_str(&format!(", {failed} failed"));
    }
    out
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_owned()
    } else {
        let mut t: String = s.chars().take(n.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

fn print_table(sessions: &[Session]) {
    println!(
        "{:<36}  {:<11}  {:<30}  {:<19}  SCENES",
        "ID", "STATE", "LABEL", "CREATED (UTC)"
    );
    for s in sessions {
        println!(
            "{:<36}  {:<11}  {:<30}  {:<19}  {}",
            s.id,
            state_name(s.state()),
            truncate(&s.label, 30),
            format_utc(s.created_unix_ms),
            scenes_summary(s)
        );
    }
}

fn print_session(s: &Session) {
    println!("id:       {}", s.id);
    println!("kind:     {}", kind_name(s.kind()));
    println!("state:    {}", state_name(s.state()));
    println!("label:    {}", s.label);
    println!("created:  {} UTC", format_utc(s.created_unix_ms));
    println!("updated:  {} UTC", format_utc(s.updated_unix_ms));
    println!("out_dir:  {}", s.out_dir);
    if !s.error.is_empty() {
        println!("error:    {}", s.error);
    }
    println!("events:   {}", s.last_seq);
    for sc in &s.scenes {
        let err = if sc.error.is_empty() {
            String::new()
        } else {
            format!(" ({})", sc.error)
        };
        println!(
            "scene:    {} {} {}/{}{err}",
            sc.scene, sc.status, sc.frames_done, sc.frames_total
        );
    }
    for a in &s.artifacts {
        println!("artifact: {} ({} bytes)", a.path, a.size_bytes);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn utc_formatting() {
        assert_eq!(format_utc(0), "1970-01-01 00:00:00");
        assert_eq!(format_utc(951_782_400_000), "2000-02-29 00:00:00");
        assert_eq!(format_utc(1_700_000_000_123), "2023-11-14 22:13:20");
    }
}
