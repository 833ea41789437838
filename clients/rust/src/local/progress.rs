//! The CLI's event sink: a progress bar per scene on a terminal, plain
//! lines otherwise (CI logs, pipes).

use std::collections::HashMap;
use std::io::IsTerminal;
use std::sync::Mutex;

use dynmesh_engine::{Event, LogLevel, Sink};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Draws engine events for a person watching a terminal.
pub struct TerminalSink {
    bars: Option<MultiProgress>,
    by_stage: Mutex<HashMap<(String, String), ProgressBar>>,
}

impl TerminalSink {
    /// Bars when stderr is a terminal, plain lines otherwise.
    pub fn new() -> Self {
        let bars = std::io::stderr().is_terminal().then(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr()));
        Self { bars, by_stage: Mutex::new(HashMap::new()) }
    }

    /// Clears finished bars.
    pub fn finish(&self) {
        if let Some(m) = &self.bars {
            let _ = m.clear();
        }
    }

    fn line(&self, text: String) {
        match &self.bars {
            Some(m) => {
                let _ = m.println(text);
            }
            None => eprintln!("{text}"),
        }
    }
}

impl Sink for TerminalSink {
    fn emit(&self, event: Event) {
        let mut stages = match self.by_stage.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        match event {
            Event::StageStarted { scene, stage, total } => match &self.bars {
                Some(m) => {
                    let bar = m.add(ProgressBar::new(total));
                    let template = if stage == dynmesh_engine::lab_run::LAB_STAGE {
                        "{prefix:>20} [{bar:30}] {msg} {elapsed_precise} eta {eta}"
                    } else {
                        "{prefix:>20} [{bar:30}] {pos}/{len} frames {elapsed_precise} eta {eta}"
                    };
                    let style = ProgressStyle::with_template(template)
                        .unwrap_or_else(|_| ProgressStyle::default_bar())
                        .progress_chars("=> ");
                    bar.set_style(style);
                    bar.set_prefix(format!("{scene} {stage}"));
                    stages.insert((scene, stage), bar);
                }
                None => eprintln!("{scene}: {stage}: {total} frames"),
            },
            Event::Progress { scene, stage, done, total } => match stages.get(&(scene.clone(), stage.clone())) {
                Some(bar) => bar.set_position(done),
                None => eprintln!("{scene}: {stage}: {done}/{total}"),
            },
            Event::StageFinished { scene, stage } => {
                if let Some(bar) = stages.remove(&(scene, stage)) {
                    bar.finish();
                }
            }
            Event::Log { level, scene, message } => {
                let tag = match level {
                    LogLevel::Error => "error",
                    LogLevel::Warn => "warning",
                    LogLevel::Info => "info",
                    LogLevel::Debug => return,
                };
                drop(stages);
                if scene.is_empty() {
                    self.line(format!("{tag}: {message}"));
                } else {
                    self.line(format!("{tag}: {scene}: {message}"));
                }
            }
            Event::SimProgress { scene, step, time, total_time, dt, steps_per_second } => {
                let msg = format!("t = {time:.4}/{total_time} step {step} dt {dt:.2e} {steps_per_second:.0} steps/s");
                match stages.get(&(scene.clone(), dynmesh_engine::lab_run::LAB_STAGE.to_string())) {
                    Some(bar) => {
                        bar.set_position(((time / total_time).clamp(0.0, 1.0) * 1000.0) as u64);
                        bar.set_message(msg);
                    }
                    None => {
                        // Plain output: about one line per second of wall time.
                        if step % 10 == 0 || time >= total_time {
                            eprintln!("{scene}: {msg}");
                        }
                    }
                }
            }
            Event::MetricRow { .. } | Event::Artifact { .. } | Event::SceneFinished { .. } => {}
        }
    }
}
