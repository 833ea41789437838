//! The Functional Map stage of a scene: eigenpairs and descriptors per
//! frame, then one map per pair of consecutive frames (landmarks, fit,
//! refinement, point-to-point map), then the analyses of the maps (diagonal
//! and isometric analysis, physical fields).
//!
//! Files, under `<out>/<scene>/`:
//! - `Transform_Matrices/FMC_T0000_T0001.npy`: `C` (`k2 × k1` float64, row
//!   `i` = eigenfunction `i` of the target frame, column `j` = eigenfunction
//!   `j` of the source frame; `C·a = b` for coefficient vectors);
//!   `Transform_Matrices/FMV_T0001_T0000.npy`: int64, entry `j` = the vertex
//!   of T0000 matched to vertex `j` of T0001; `Transform_Matrices/functional_maps.csv`
//!   (one row per pair: sizes, landmarks, energy terms, injectivity, timings);
//! - `Landmarks/landmarks_T0000_T0001.npy`: the landmark pairs used (`m × 2`
//!   int64, `(vertex of T0000, vertex of T0001)`), written whenever
//!   landmarks are in use (`0 × 2` when the automatic ones were all rejected);
//! - `Diagonal_analysis/…`, `Isometric_analysis/…` (`dynmesh-map-analysis`),
//!   `Physical_fields/…` (`dynmesh-fields`).
//!
//! The stage runs before the per-frame stages, so that the Reeb options that
//! follow the maps (`normal_displacement`, `source_follow: 'map'`) find them.
//! A frame that cannot be read or solved fails the pairs it belongs to; the
//! other pairs are still written. Cancellation is checked between frames
//! and between pairs.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use dynmesh_landmarks::{DescriptorRows, LandmarkSpec, Pair, PrecomputedLandmarks};
use dynmesh_maps::{
    DescriptorParams, DescriptorSpec, Descriptors, Family, FitProblem, FunctionalMap,
    ExtrinsicTerm, MapSide, RefineOptions, compute_descriptors, refine_extrinsic,
    required_eigenpairs, spectral_filters,
};
use dynmesh_mesh::TriMesh;
use dynmesh_report::{Column, ColumnKind, Row, Table};
use dynmesh_spectral::{EigenOptions, Eigenpairs};
use rayon::prelude::*;

use crate::fmap_config::FunctionalMapParams;
use crate::pipeline::StageOutput;
use crate::progress::{CancelToken, Event, LogLevel, Sink};
use crate::scenes::Scene;

/// The stage's name in progress events and its table name in metric rows.
pub const STAGE: &str = "Functional_Map";
/// Result folder of the maps.
pub const MAPS_DIR: &str = "Transform_Matrices";
/// Result folder of the landmarks used.
pub const LANDMARKS_DIR: &str = "Landmarks";
/// Summary table of the maps, in [`MAPS_DIR`].
pub const MAPS_CSV: &str = "functional_maps.csv";

/// Columns of the per-pair rows (streamed and in [`MAPS_CSV`]).
const COLUMNS: &[(&str, ColumnKind)] = &[
    ("source", ColumnKind::Integer),
    ("target", ColumnKind::Integer),
    ("k1", ColumnKind::Integer),
    ("k2", ColumnKind::Integer),
    ("n_landmarks", ColumnKind::Integer),
    ("energy_descr", ColumnKind::Float),
    ("energy_lap", ColumnKind::Float),
    ("energy_dcomm", ColumnKind::Float),
    ("energy_orient", ColumnKind::Float),
    ("refine_iterations", ColumnKind::Integer),
    ("p2p_injectivity", ColumnKind::Float),
    ("fit_seconds", ColumnKind::Float),
    ("refine_seconds", ColumnKind::Float),
];

/// What one frame contributes: its mesh, eigenpairs and descriptors.
struct FrameData {
    mesh: TriMesh,
    eigenpairs: Eigenpairs,
    descriptors: Descriptors,
}

/// One finished pair.
struct PairResult {
    map: FunctionalMap,
    p2p: Vec<u32>,
    values: Vec<f64>,
}

/// `<scene>/FMC_T{s}_T{t}.npy`-style names.
pub fn fmc_name(s: usize, t: usize) -> String {
    format!("FMC_T{s:04}_T{t:04}.npy")
}

/// The point-to-point map file of the pair `s → t` (entry `j`: vertex of `s` matched to vertex `j` of `t`).
pub fn fmv_name(s: usize, t: usize) -> String {
    format!("FMV_T{t:04}_T{s:04}.npy")
}

pub(crate) struct FunctionalMapStage<'a> {
    scene: &'a Scene,
    params: &'a FunctionalMapParams,
    out_root: &'a Path,
    sink: &'a dyn Sink,
    cancel: &'a CancelToken,
}

impl<'a> FunctionalMapStage<'a> {
    pub(crate) fn new(
        scene: &'a Scene,
        params: &'a FunctionalMapParams,
        out_root: &'a Path,
        sink: &'a dyn Sink,
        cancel: &'a CancelToken,
    ) -> Self {
        Self {
            scene,
            params,
            out_root,
            sink,
            cancel,
        }
    }

    fn log(&self, level: LogLevel, message: String) {
        self.sink.emit(Event::Log {
            level,
            scene: self.scene.name.clone(),
            message,
        });
    }

    fn rel(&self, parts: &[&str]) -> PathBuf {
        let mut p = PathBuf::from(&self.scene.name);
        for part in parts {
            p.push(part);
        }
        p
    }

    fn artifact(&self, rel: &Path, kind: &str, out: &mut StageOutput) {
        self.sink.emit(Event::Artifact {
            scene: self.scene.name.clone(),
            path: rel.to_path_buf(),
            kind: kind.into(),
        });
        out.artifacts.push(rel.to_path_buf());
    }

    /// Runs the whole stage. Returns when every pair is done or the run is cancelled.
    pub(crate) fn run(self) -> (StageOutput, bool) {
        let mut out = StageOutput {
            artifacts: Vec::new(),
            errors: Vec::new(),
        };
        let n = self.scene.frames.len();
        let scene_dir = self.out_root.join(&self.scene.name);
        if let Err(e) = clear_previous_outputs(&scene_dir) {
            self.log(LogLevel::Error, e.clone());
            out.errors.push(e);
            return (out, false);
        }
        let landmarks = match self.landmark_source(&scene_dir, n) {
            Ok(l) => l,
            Err(e) => {
                self.log(LogLevel::Error, e.clone());
                out.errors.push(e);
                return (out, false);
            }
        };

        // 1. Frames: mesh, eigenpairs, descriptors.
        let frames = self.frames();
        let mut cancelled = self.cancel.is_cancelled();
        for (i, f) in frames.iter().enumerate() {
            if let Err(e) = f {
                out.errors
                    .push(format!("{}: {e}", self.scene.frame_name(i)));
            }
        }

        // 2. Pairs.
        let n_pairs = n.saturating_sub(1);
        let total = n_pairs as u64;
        self.sink.emit(Event::StageStarted {
            scene: self.scene.name.clone(),
            stage: STAGE.into(),
            total,
        });
        let done = AtomicU64::new(0);
        let results: Vec<Mutex<Option<Result<PairResult, String>>>> =
            (0..n_pairs).map(|_| Mutex::new(None)).collect();
        if !cancelled {
            (0..n_pairs).into_par_iter().for_each(|p| {
                if self.cancel.is_cancelled() {
                    return;
                }
                let r = match (&frames[p], &frames[p + 1]) {
                    (Ok(a), Ok(b)) => self.pair(p, a, b, &landmarks),
                    _ => Err(format!(
                        "pair {}: skipped, a frame of it failed",
                        dynmesh_fields::transition_label(p, p + 1)
                    )),
                };
                if let Err(e) = &r {
                    self.log(LogLevel::Error, e.clone());
                }
                if let Ok(mut slot) = results[p].lock() {
                    *slot = Some(r);
                }
                let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                self.sink.emit(Event::Progress {
                    scene: self.scene.name.clone(),
                    stage: STAGE.into(),
                    done: d,
                    total,
                });
            });
        }
        let results: Vec<Option<Result<PairResult, String>>> = results
            .into_iter()
            .map(|m| m.into_inner().unwrap_or_else(|p| p.into_inner()))
            .collect();
        if results.iter().any(Option::is_none) {
            cancelled = true;
            self.log(
                LogLevel::Warn,
                "cancelled: the functional maps of some pairs were not computed".into(),
            );
        }
        self.sink.emit(Event::StageFinished {
            scene: self.scene.name.clone(),
            stage: STAGE.into(),
        });

        // Files of every finished pair, the summary table.
        let mut table_rows = Vec::new();
        let mut maps: Vec<Option<&PairResult>> = Vec::with_capacity(n_pairs);
        for (p, r) in results.iter().enumerate() {
            match r {
                Some(Ok(res)) => {
                    table_rows.push(Row::new(
                        dynmesh_fields::transition_label(p, p + 1),
                        res.values.clone(),
                    ));
                    maps.push(Some(res));
                }
                Some(Err(e)) => {
                    out.errors.push(e.clone());
                    maps.push(None);
                }
                None => maps.push(None),
            }
        }
        for (p, m) in maps.iter().enumerate() {
            if m.is_some() {
                self.artifact(&self.rel(&[MAPS_DIR, &fmc_name(p, p + 1)]), "npy", &mut out);
                self.artifact(&self.rel(&[MAPS_DIR, &fmv_name(p, p + 1)]), "npy", &mut out);
                if landmarks.is_some() {
                    self.artifact(
                        &self.rel(&[LANDMARKS_DIR, &landmarks_name(p)]),
                        "npy",
                        &mut out,
                    );
                }
            }
        }
        let columns = COLUMNS.iter().map(|(n, k)| Column::new(*n, *k)).collect();
        let mut table = Table::new("pair", columns);
        table.rows = table_rows;
        let csv = self.rel(&[MAPS_DIR, MAPS_CSV]);
        match table.write(&self.out_root.join(&csv)) {
            Ok(()) => self.artifact(&csv, "csv", &mut out),
            Err(e) => out.errors.push(e.to_string()),
        }
        if cancelled {
            return (out, true);
        }

        // 3. Analyses of the maps.
        let labelled: Vec<(String, dynmesh_map_analysis::Matrix)> = maps
            .iter()
            .enumerate()
            .filter_map(|(p, m)| m.map(|m| (p, m)))
            .filter_map(|(p, m)| {
                row_major(&m.map).map(|mat| (dynmesh_map_analysis::pair_label(p, p + 1), mat))
            })
            .collect();
        if self.params.diagonal_analysis {
            match dynmesh_map_analysis::diagonal_analysis(&scene_dir, &labelled) {
                Ok(rep) => self.artifacts_under(&rep.files, &mut out),
                Err(e) => self.fail(format!("Diagonal_analysis: {e}"), &mut out),
            }
        }
        if self.params.isometric_analysis {
            match dynmesh_map_analysis::isometric_analysis(&scene_dir, &labelled) {
                Ok(rep) => self.artifacts_under(&rep.files, &mut out),
                Err(e) => self.fail(format!("Isometric_analysis: {e}"), &mut out),
            }
        }
        if self.params.physical_fields {
            self.physical_fields(&frames, &maps, &scene_dir, &mut out);
        }
        (out, false)
    }

    fn fail(&self, e: String, out: &mut StageOutput) {
        self.log(LogLevel::Error, e.clone());
        out.errors.push(e);
    }

    /// Registers files written by a library under the scene folder.
    fn artifacts_under(&self, files: &[PathBuf], out: &mut StageOutput) {
        for f in files {
            let rel = f
                .strip_prefix(self.out_root)
                .map(Path::to_path_buf)
                .unwrap_or_else(|_| f.clone());
            let kind = f
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("file")
                .to_string();
            self.artifact(&rel, &kind, out);
        }
    }

    /// The physical fields of the longest run of frames from frame 0 whose maps all exist.
    fn physical_fields(
        &self,
        frames: &[Result<FrameData, String>],
        maps: &[Option<&PairResult>],
        scene_dir: &Path,
        out: &mut StageOutput,
    ) {
        let mut meshes: Vec<TriMesh> = Vec::new();
        let mut p2p: Vec<&[u32]> = Vec::new();
        for (i, f) in frames.iter().enumerate() {
            let Ok(f) = f else { break };
            if i > 0 {
                let Some(Some(m)) = maps.get(i - 1) else {
                    break;
                };
                p2p.push(&m.p2p);
            }
            meshes.push(f.mesh.clone());
        }
        if meshes.len() < frames.len() {
            self.fail(
                format!(
                    "Physical_fields: computed for frames 0..{} only (a frame or map after it is missing)",
                    meshes.len()
                ),
                out,
            );
        }
        if meshes.is_empty() {
            return;
        }
        let result =
            dynmesh_fields::compute_sequence(&meshes, &p2p, self.params.dt).and_then(|seq| {
                dynmesh_fields::write_physical_fields(
                    &scene_dir.join(dynmesh_fields::PHYSICAL_FIELDS_DIR),
                    &meshes,
                    &seq,
                    true,
                )
            });
        match result {
            Ok(files) => {
                let mut all = files.frames.clone();
                all.push(files.csv.clone());
                all.extend(files.plots.iter().cloned());
                self.artifacts_under(&all, out);
            }
            Err(e) => self.fail(format!("Physical_fields: {e}"), out),
        }
    }

    /// Where the landmarks of each pair come from; `None` when no landmarks are used.
    fn landmark_source(
        &self,
        scene_dir: &Path,
        n_frames: usize,
    ) -> Result<Option<Landmarks>, String> {
        let spec = self.params.effective_landmarks();
        Ok(match spec {
            LandmarkSpec::None => None,
            LandmarkSpec::Auto => Some(Landmarks::Auto),
            LandmarkSpec::Precomputed => {
                let path = dynmesh_landmarks::precomputed_path(scene_dir);
                if !path.exists() {
                    return Err(format!(
                        "Functional_Map.landmarks: 'precomputed' needs {} (one (m, 2) list of vertex pairs per transformation)",
                        path.display()
                    ));
                }
                let pre = PrecomputedLandmarks::read(&path).map_err(|e| e.to_string())?;
                for w in pre.coverage_warnings(n_frames.saturating_sub(1)) {
                    self.log(LogLevel::Warn, w);
                }
                Some(Landmarks::Precomputed(pre))
            }
            explicit => {
                for w in explicit
                    .coverage_warnings(n_frames.saturating_sub(1), "Functional_Map.landmarks")
                {
                    self.log(LogLevel::Warn, w);
                }
                Some(Landmarks::Explicit(explicit))
            }
        })
    }

    /// Reads, solves and describes every frame (parallel).
    fn frames(&self) -> Vec<Result<FrameData, String>> {
        let n = self.scene.frames.len();
        let stage = "Eigenpairs";
        self.sink.emit(Event::StageStarted {
            scene: self.scene.name.clone(),
            stage: stage.into(),
            total: n as u64,
        });
        let done = AtomicU64::new(0);
        let spec = match self.effective_descriptor() {
            Ok(s) => s,
            Err(e) => return (0..n).map(|_| Err(e.clone())).collect(),
        };
        let frames = (0..n)
            .into_par_iter()
            .map(|i| {
                if self.cancel.is_cancelled() {
                    return Err("cancelled".to_string());
                }
                let r = self.frame(i, &spec);
                if let Err(e) = &r {
                    self.log(LogLevel::Error, e.clone());
                }
                let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                self.sink.emit(Event::Progress {
                    scene: self.scene.name.clone(),
                    stage: stage.into(),
                    done: d,
                    total: n as u64,
                });
                r
            })
            .collect();
        self.sink.emit(Event::StageFinished {
            scene: self.scene.name.clone(),
            stage: stage.into(),
        });
        frames
    }

    /// Reads frame `i` and computes its eigenpairs (`k_eigenvalues`,
    /// extended to what the refinement and `k_smooth` need, at most `n − 1`)
    /// and descriptors.
    fn frame(&self, i: usize, spec: &DescriptorSpec) -> Result<FrameData, String> {
        let path = &self.scene.frames[i];
        let mesh = dynmesh_meshio::read_mesh(path).map_err(|e| e.to_string())?;
        let n = mesh.n_vertices();
        let p = self.params;
        let k = p
            .k_eigenvalues
            .max(required_eigenpairs(&self.refine_choice(), p.k1, p.k2, n))
            .max(p.k_smooth)
            .min(n.saturating_sub(1));
        if k < self.params.k1.max(self.params.k2) {
            return Err(format!(
                "{}: {n} vertices are too few for k_eigenfunctions ({}, {})",
                path.display(),
                self.params.k1,
                self.params.k2
            ));
        }
        let eigenpairs = dynmesh_spectral::eigenpairs(&mesh, k, &EigenOptions::default())
            .map_err(|e| format!("{}: eigenpairs: {e}", path.display()))?;
        let descriptors = compute_descriptors(&mesh, &eigenpairs, spec, &self.descriptor_params())
            .map_err(|e| format!("{}: descriptors: {e}", path.display()))?;
        Ok(FrameData {
            mesh,
            eigenpairs,
            descriptors,
        })
    }

    fn descriptor_params(&self) -> DescriptorParams {
        let p = self.params;
        DescriptorParams {
            n_descr: p.n_descr,
            subsample_step: p.subsample_step,
            k_smooth: p.k_smooth,
            nu: p.nu,
            min_l: p.min_l,
            max_l: p.max_l,
            ..DescriptorParams::default()
        }
    }

    fn refine_choice(&self) -> dynmesh_maps::Refine {
        self.params.refine
    }

    /// `descriptor`, with the XYZ block of `symmetry_mode: extrinsic` added at
    /// `xyz_weight` (the other shares scaled by `1 − xyz_weight`), unless the
    /// descriptor already has an XYZ family.
    fn effective_descriptor(&self) -> Result<DescriptorSpec, String> {
        let p = self.params;
        if !p.symmetry.extrinsic {
            return Ok(p.descriptor.clone());
        }
        p.descriptor
            .with_xyz_share(p.xyz_weight)
            .map_err(|e| format!("Functional_Map.descriptor with XYZ: {e}"))
    }

    /// The spectral family localised at the landmarks.
    fn landmark_family(&self) -> Family {
        if let Some(f) = self
            .params
            .landmark_params
            .descriptor
            .as_deref()
            .and_then(Family::from_name)
        {
            return f;
        }
        self.params
            .descriptor
            .terms()
            .iter()
            .map(|(f, _)| *f)
            .find(|f| f.is_spectral())
            .unwrap_or(Family::Wks)
    }

    /// One pair `p → p+1`: landmarks, fit, refinement, files.
    fn pair(
        &self,
        p: usize,
        a: &FrameData,
        b: &FrameData,
        landmarks: &Option<Landmarks>,
    ) -> Result<PairResult, String> {
        let label = dynmesh_fields::transition_label(p, p + 1);
        let pairs = self
            .landmarks_of(p, a, b, landmarks)
            .map_err(|e| format!("pair {label}: landmarks: {e}"))?;
        let scene_dir = self.out_root.join(&self.scene.name);
        if let Some(pairs) = &pairs {
            let flat: Vec<i64> = pairs
                .iter()
                .flat_map(|&(s, t)| [i64::from(s), i64::from(t)])
                .collect();
            let path = scene_dir.join(LANDMARKS_DIR).join(landmarks_name(p));
            dynmesh_report::npy::write_npy_i64(&path, &[pairs.len(), 2], &flat)
                .map_err(|e| e.to_string())?;
        }
        let (d1, d2) = self
            .pair_descriptors(a, b, pairs.as_deref().unwrap_or(&[]))
            .map_err(|e| format!("pair {label}: {e}"))?;
        let mut weights = self.params.fit;
        if !self.params.symmetry.orientation {
            weights.w_orient = 0.0;
        }
        let t0 = Instant::now();
        let src = MapSide {
            mesh: &a.mesh,
            eigenpairs: &a.eigenpairs,
            k: self.params.k1,
            descriptors: &d1,
        };
        let tgt = MapSide {
            mesh: &b.mesh,
            eigenpairs: &b.eigenpairs,
            k: self.params.k2,
            descriptors: &d2,
        };
        let problem =
            FitProblem::new(src, tgt, &weights).map_err(|e| format!("pair {label}: fit: {e}"))?;
        let fitted = problem
            .solve()
            .map_err(|e| format!("pair {label}: fit: {e}"))?;
        let fit_seconds = t0.elapsed().as_secs_f64();
        let e = problem
            .energy(&fitted.c)
            .map_err(|e| format!("pair {label}: fit: {e}"))?;
        let t1 = Instant::now();
        // `extrinsic`: the searches of the refinement also compare the
        // (rigidly re-aligned) vertex positions; weight 0 is plain `refine`.
        let term = ExtrinsicTerm {
            weight: if self.params.symmetry.extrinsic {
                self.params.extrinsic_weight
            } else {
                0.0
            },
            realign: true,
            polish: self.params.extrinsic_polish,
        };
        let refined = refine_extrinsic(
            &fitted,
            &a.mesh,
            &b.mesh,
            &a.eigenpairs,
            &b.eigenpairs,
            &self.refine_choice(),
            &RefineOptions::default(),
            &term,
        )
        .map_err(|e| format!("pair {label}: refinement: {e}"))?;
        let refine_seconds = t1.elapsed().as_secs_f64();
        let map = refined.map;
        let p2p = refined.p2p_21;

        let dir = scene_dir.join(MAPS_DIR);
        let c = row_major_values(&map);
        dynmesh_report::npy::write_npy_f64(&dir.join(fmc_name(p, p + 1)), &[map.k2, map.k1], &c)
            .map_err(|e| e.to_string())?;
        let v: Vec<i64> = p2p.iter().map(|&x| i64::from(x)).collect();
        dynmesh_report::npy::write_npy_i64(&dir.join(fmv_name(p, p + 1)), &[v.len()], &v)
            .map_err(|e| e.to_string())?;

        let mut reached = vec![false; a.mesh.n_vertices()];
        for &x in &p2p {
            if let Some(r) = reached.get_mut(x as usize) {
                *r = true;
            }
        }
        let injectivity =
            reached.iter().filter(|&&r| r).count() as f64 / reached.len().max(1) as f64;
        let values = vec![
            p as f64,
            (p + 1) as f64,
            map.k1 as f64,
            map.k2 as f64,
            pairs.as_ref().map_or(0, Vec::len) as f64,
            e.descr,
            e.lap,
            e.dcomm,
            e.orient,
            refined.iterations as f64,
            injectivity,
            fit_seconds,
            refine_seconds,
        ];
        self.sink.emit(Event::MetricRow {
            scene: self.scene.name.clone(),
            table: STAGE.into(),
            frame: self.scene.frame_name(p + 1),
            frame_index: p + 1,
            columns: COLUMNS.iter().map(|(n, _)| n.to_string()).collect(),
            values: values.clone(),
        });
        Ok(PairResult { map, p2p, values })
    }

    /// The landmark pairs of pair `p`, `None` when landmarks are not in use.
    fn landmarks_of(
        &self,
        p: usize,
        a: &FrameData,
        b: &FrameData,
        landmarks: &Option<Landmarks>,
    ) -> Result<Option<Vec<Pair>>, String> {
        let (n1, n2) = (a.mesh.n_vertices(), b.mesh.n_vertices());
        let Some(source) = landmarks else {
            return Ok(None);
        };
        let pairs = match source {
            Landmarks::Explicit(spec) => spec
                .check(p, n1, n2, "Functional_Map.landmarks")
                .map_err(|e| e.to_string())?
                .unwrap_or_default(),
            Landmarks::Precomputed(pre) => pre
                .check(p, n1, n2)
                .map_err(|e| e.to_string())?
                .unwrap_or_default(),
            Landmarks::Auto => {
                let lp = &self.params.landmark_params;
                // Hybrid matching compares the whole frame descriptor: with
                // `extrinsic` its XYZ block tells a landmark from its mirror
                // twin, whose intrinsic signatures are the same.
                let rows = DescriptorRows {
                    source: &a.descriptors.data,
                    target: &b.descriptors.data,
                    n_columns: a.descriptors.n_columns,
                };
                let auto = dynmesh_landmarks::auto_landmarks(&a.mesh, &b.mesh, lp, Some(&rows))
                    .map_err(|e| e.to_string())?;
                let label = dynmesh_fields::transition_label(p, p + 1);
                for w in &auto.warnings {
                    self.log(LogLevel::Warn, format!("pair {label}: {w}"));
                }
                if self.params.verbose {
                    for line in auto.report_lines() {
                        self.log(LogLevel::Info, format!("pair {label}: {line}"));
                    }
                }
                auto.pairs
            }
        };
        Ok(Some(pairs))
    }

    /// The descriptor matrices of both frames for pair `p`: the frame's
    /// descriptors, then the landmark-localised block (energy
    /// `landmark_params.weight` relative to the descriptor energy, which is 1).
    fn pair_descriptors(
        &self,
        a: &FrameData,
        b: &FrameData,
        pairs: &[Pair],
    ) -> Result<(Vec<f64>, Vec<f64>), String> {
        if pairs.is_empty() || self.params.landmark_params.weight <= 0.0 {
            return Ok((a.descriptors.data.clone(), b.descriptors.data.clone()));
        }
        let family = self.landmark_family();
        let n_scales = (self.params.n_descr / self.params.subsample_step).max(1);
        // The same scales on both frames (chosen from the source spectrum).
        let dp = self.descriptor_params();
        let filters1 = spectral_filters(
            family,
            &a.eigenpairs.values,
            &a.eigenpairs.values,
            n_scales,
            &dp,
        )
        .map_err(|e| e.to_string())?;
        let filters2 = spectral_filters(
            family,
            &a.eigenpairs.values,
            &b.eigenpairs.values,
            n_scales,
            &dp,
        )
        .map_err(|e| e.to_string())?;
        let (l1, l2) = dynmesh_landmarks::localized_descriptor_pair(
            &a.eigenpairs,
            &filters1,
            &b.eigenpairs,
            &filters2,
            pairs,
        )
        .map_err(|e| e.to_string())?;
        let w = self.params.landmark_params.weight;
        let append = |base: &[f64], block, mass: &[f64]| {
            dynmesh_landmarks::append_with_energy(base, block, mass, w).map_err(|e| e.to_string())
        };
        let d1 = append(&a.descriptors.data, l1, &a.eigenpairs.mass)?;
        let d2 = append(&b.descriptors.data, l2, &b.eigenpairs.mass)?;
        Ok((d1, d2))
    }
}

/// Where each pair's landmarks come from.
enum Landmarks {
    Auto,
    Precomputed(PrecomputedLandmarks),
    Explicit(LandmarkSpec),
}

fn landmarks_name(p: usize) -> String {
    format!("landmarks_T{p:04}_T{:04}.npy", p + 1)
}

/// `C` in row-major order (`k2` rows of `k1`), as numpy writes a C-ordered array.
fn row_major_values(map: &FunctionalMap) -> Vec<f64> {
    let mut out = Vec::with_capacity(map.k1 * map.k2);
    for i in 0..map.k2 {
        for j in 0..map.k1 {
            out.push(map.c[i + map.k2 * j]);
        }
    }
    out
}

fn row_major(map: &FunctionalMap) -> Option<dynmesh_map_analysis::Matrix> {
    dynmesh_map_analysis::Matrix::new(map.k2, map.k1, row_major_values(map)).ok()
}

/// Removes the maps, landmarks and analyses of an earlier run, so that a
/// shorter sequence never leaves stale pairs behind.
fn clear_previous_outputs(scene_dir: &Path) -> Result<(), String> {
    let dirs = [
        MAPS_DIR,
        LANDMARKS_DIR,
        dynmesh_map_analysis::DIAGONAL_DIR,
        dynmesh_map_analysis::ISOMETRIC_DIR,
        dynmesh_fields::PHYSICAL_FIELDS_DIR,
    ];
    for d in dirs {
        let dir = scene_dir.join(d);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|e| {
                format!("{}: cannot clear the previous results: {e}", dir.display())
            })?;
        }
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("{}: cannot create the folder: {e}", dir.display()))?;
    }
    Ok(())
}
