//! Checks a config against the data before anything runs: explicit vertex
//! indices of the Reeb options must exist in the frames they apply to, so a
//! bad index is a config error naming the parameter (and the daemon's
//! `INVALID_ARGUMENT`), not a failure halfway through a run.
//!
//! Only frames that an explicit index applies to are read, and only when the
//! config has explicit indices; unreadable frames are left to the run, which
//! reports them with their file and line.

use crate::config::{ConfigError, RunConfig, SceneParams};
use crate::reeb_config::VertexChoice;
use crate::scenes;

impl RunConfig {
    /// Explicit `source_idx`, `sink_idx` and `vertex_ref_index` values are below
    /// the vertex count of each frame they apply to.
    pub(crate) fn check_vertex_indices(&self) -> Result<(), ConfigError> {
        let Ok(found) = scenes::discover(self.data_root()) else { return Ok(()) };
        for scene in &found {
            let Some(params) = self.params_for(&scene.name) else { continue };
            let prefix = if self.is_batch() { format!("{}.", scene.name) } else { String::new() };
            check_scene(self, params, scene, &prefix)?;
        }
        Ok(())
    }
}

fn check_scene(config: &RunConfig, params: &SceneParams, scene: &scenes::Scene, prefix: &str) -> Result<(), ConfigError> {
    let Some(reeb) = params.reeb.as_ref().filter(|r| r.compute) else { return Ok(()) };
    let options = [("source_idx", &reeb.source), ("sink_idx", &reeb.sink), ("vertex_ref_index", &reeb.vertex_ref)];
    // With source_follow, only the first frame's vertices are given.
    let n_frames = if reeb.source_follow_map { scene.frames.len().min(1) } else { scene.frames.len() };
    let mut counts: Vec<Option<usize>> = vec![None; n_frames];
    for (name, choice) in options {
        for i in 0..n_frames {
            let indices: Vec<u32> = match choice {
                Some(VertexChoice::Every(v)) => v.clone(),
                Some(VertexChoice::PerFrame(per)) => per.get(i).cloned().flatten().unwrap_or_default(),
                _ => continue,
            };
            let Some(&largest) = indices.iter().max() else { continue };
            let n = match counts[i] {
                Some(n) => n,
                None => match dynmesh_meshio::read_mesh(&scene.frames[i]) {
                    Ok(m) => {
                        counts[i] = Some(m.n_vertices());
                        m.n_vertices()
                    }
                    Err(_) => continue,
                },
            };
            if largest as usize >= n {
                return Err(ConfigError::Invalid {
                    source_name: config.source_name().to_string(),
                    field: format!("{prefix}Reeb_Graph.{name}"),
                    expected: format!("vertex indices below {n} ({} has {n} vertices)", scene.frame_name(i)),
                    found: format!("vertex {largest}"),
                });
            }
        }
    }
    Ok(())
}
