//! Checks a config against the data before anything runs: explicit vertex
//! indices of the Reeb options and explicit `Functional_Map.landmarks` must
//! exist in the frames they apply to, so a bad index is a config error
//! naming the parameter (and the daemon's `INVALID_ARGUMENT`), not a failure
//! halfway through a run.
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
    check_landmarks(config, params, scene, prefix)?;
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

/// Explicit landmark lists against the vertex counts of both frames of each pair.
fn check_landmarks(config: &RunConfig, params: &SceneParams, scene: &scenes::Scene, prefix: &str) -> Result<(), ConfigError> {
    let Some(fm) = params.functional_map.as_ref().filter(|f| f.any() && f.landmarks.is_explicit()) else { return Ok(()) };
    let field = format!("{prefix}Functional_Map.landmarks");
    let mut counts: Vec<Option<usize>> = vec![None; scene.frames.len()];
    let mut count = |i: usize| -> Option<usize> {
        if counts[i].is_none() {
            counts[i] = dynmesh_meshio::read_mesh(&scene.frames[i]).ok().map(|m| m.n_vertices());
        }
        counts[i]
    };
    for p in 0..scene.frames.len().saturating_sub(1) {
        if fm.landmarks.resolve(p).is_none() {
            continue;
        }
        let (Some(n1), Some(n2)) = (count(p), count(p + 1)) else { continue };
        if let Err(e) = fm.landmarks.check(p, n1, n2, &field) {
            return Err(ConfigError::Invalid {
                source_name: config.source_name().to_string(),
                field,
                expected: format!(
                    "vertex indices of {} ({n1} vertices) and {} ({n2} vertices)",
                    scene.frame_name(p),
                    scene.frame_name(p + 1)
                ),
                found: e.to_string(),
            });
        }
    }
    Ok(())
}
