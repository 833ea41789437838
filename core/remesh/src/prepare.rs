//! The spec's `prepare_mesh`: repair → remesh → relax → orient → normalise.

use std::f64::consts::PI;
use std::time::Instant;

use dynmesh_mesh::{Topology, TriMesh};

use crate::acvd::remesh_acvd;
use crate::bvh::SurfaceProjector;
use crate::error::PrepareError;
use crate::geom::{QualityStats, volume_centroid};
use crate::implicit::remesh_implicit;
use crate::normalize::Normalization;
use crate::options::{PrepareOptions, RemeshMethod};
use crate::relax::{RelaxReport, relax_onto};
use crate::repair::{RepairReport, keep_largest_component, repair};

/// A mesh ready for simulation, with the map back to the input units.
#[derive(Debug, Clone)]
pub struct PreparedMesh {
    /// The prepared surface: closed, manifold, faces counter-clockwise seen
    /// from outside (signed volume > 0); in simulation units (`R_eq = 1`,
    /// volume centroid at the origin) when `normalize_size`, else in the
    /// input units.
    pub mesh: TriMesh,
    /// `simulated = (physical − center) · scale` (identity when
    /// `normalize_size` is false).
    pub normalization: Normalization,
    /// What was done.
    pub report: PrepareReport,
}

impl PreparedMesh {
    /// Maps simulated positions (e.g. a frame of a simulation started from
    /// [`PreparedMesh::mesh`]) back to the input units.
    pub fn to_physical_units(&self, vertices: &[[f64; 3]]) -> Vec<[f64; 3]> {
        self.normalization.to_physical_units(vertices)
    }

    /// Maps positions in the input units to simulation units.
    pub fn to_simulation_units(&self, vertices: &[[f64; 3]]) -> Vec<[f64; 3]> {
        self.normalization.to_simulation_units(vertices)
    }
}

/// What [`prepare_mesh`] did (plain data).
#[derive(Debug, Clone, PartialEq)]
pub struct PrepareReport {
    /// Vertices of the input.
    pub input_vertices: usize,
    /// Faces of the input.
    pub input_faces: usize,
    /// The repair step.
    pub repair: RepairReport,
    /// Connected components dropped (all but the one of largest area).
    pub components_removed: usize,
    /// Euler characteristic of the repaired input (its largest component).
    pub input_euler_characteristic: i64,
    /// The method asked for.
    pub method_requested: RemeshMethod,
    /// The method actually used ([`RemeshMethod::None`] when the
    /// connectivity was kept).
    pub method_used: RemeshMethod,
    /// The vertex count asked for.
    pub target_vertices: Option<usize>,
    /// Fallbacks taken and options ignored, in words.
    pub notes: Vec<String>,
    /// Vertices of the result.
    pub output_vertices: usize,
    /// Faces of the result.
    pub output_faces: usize,
    /// Face quality `q_f = 4√3A/Σ|e|²` of the input as given.
    pub quality_input: QualityStats,
    /// Face quality after remeshing, before relaxation.
    pub quality_remeshed: QualityStats,
    /// Face quality of the result.
    pub quality_output: QualityStats,
    /// The relaxation step.
    pub relax: RelaxReport,
    /// Whether every face of the result has `q_f ≥ min_quality`.
    pub quality_target_met: bool,
    /// Whether the orientation of the surface was reversed to face outwards.
    pub orientation_flipped: bool,
    /// Whether the result is closed and manifold.
    pub watertight: bool,
    /// Euler characteristic `V − E + F` of the result.
    pub euler_characteristic: i64,
    /// Genus of the result (`(2 − χ)/2`, one component).
    pub genus: i64,
    /// Enclosed volume of the result in the input units cubed.
    pub physical_volume: f64,
    /// Equivalent-sphere radius of the result in the input units.
    pub physical_radius: f64,
    /// Wall-clock time of the repair, in milliseconds.
    pub repair_ms: f64,
    /// Wall-clock time of the remeshing, in milliseconds.
    pub remesh_ms: f64,
    /// Wall-clock time of the relaxation, in milliseconds.
    pub relax_ms: f64,
    /// Total wall-clock time, in milliseconds.
    pub total_ms: f64,
}

impl PrepareReport {
    /// A human-readable log, one line per item.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!(
            "prepare_mesh: input {} vertices, {} faces",
            self.input_vertices, self.input_faces
        )];
        out.extend(self.repair.lines());
        if self.components_removed > 0 {
            out.push(format!(
                "  kept the largest component, {} smaller removed",
                self.components_removed
            ));
        }
        let target = self
            .target_vertices
            .map_or("none".to_string(), |t| t.to_string());
        out.push(format!(
            "remesh: requested '{}', used '{}', target {}, result {} vertices / {} faces",
            self.method_requested,
            self.method_used,
            target,
            self.output_vertices,
            self.output_faces
        ));
        for n in &self.notes {
            out.push(format!("  note: {n}"));
        }
        out.push(format!(
            "relax: {} iterations, {} edge flips, min quality {:.3} -> {:.3} (target {:.2}{})",
            self.relax.iterations,
            self.relax.flips,
            self.quality_remeshed.min,
            self.quality_output.min,
            self.relax.min_quality,
            if self.quality_target_met {
                ", met"
            } else {
                ", NOT met"
            }
        ));
        out.push(format!(
            "quality (min / mean): input {:.3} / {:.3}, remeshed {:.3} / {:.3}, output {:.3} / {:.3}",
            self.quality_input.min,
            self.quality_input.mean,
            self.quality_remeshed.min,
            self.quality_remeshed.mean,
            self.quality_output.min,
            self.quality_output.mean
        ));
        out.push(format!(
            "surface: {}, Euler characteristic {} (input {}), genus {}, orientation {}",
            if self.watertight {
                "closed manifold"
            } else {
                "NOT closed manifold"
            },
            self.euler_characteristic,
            self.input_euler_characteristic,
            self.genus,
            if self.orientation_flipped {
                "flipped to face outwards"
            } else {
                "kept (outward)"
            }
        ));
        out.push(format!(
            "size: volume {:.6e}, R_eq {:.6e} (input units)",
            self.physical_volume, self.physical_radius
        ));
        out.push(format!(
            "time: repair {:.1} ms, remesh {:.1} ms, relax {:.1} ms, total {:.1} ms",
            self.repair_ms, self.remesh_ms, self.relax_ms, self.total_ms
        ));
        out
    }
}

fn apply(n: &Normalization, m: &TriMesh) -> Result<TriMesh, PrepareError> {
    Ok(TriMesh::new(
        n.to_simulation_units(m.vertices()),
        m.faces().to_vec(),
    )?)
}

/// Smallest accepted `V / A^{3/2}` (a sphere has `1/(6√π) ≈ 0.094`): below
/// it the "volume" is rounding noise of a flat or doubled sheet.
const MIN_VOLUME_RATIO: f64 = 1e-9;

fn unit_normalization(m: &TriMesh) -> Option<(Normalization, f64)> {
    let (c, vol) = volume_centroid(m.vertices(), m.faces())?;
    let area = dynmesh_mesh::area(m);
    if vol.is_nan() || vol <= MIN_VOLUME_RATIO * area.powf(1.5) {
        return None;
    }
    let r = (3.0 * vol / (4.0 * PI)).cbrt();
    (r > 0.0 && r.is_finite()).then_some((
        Normalization {
            scale: 1.0 / r,
            center: c,
        },
        vol,
    ))
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Prepares `mesh` for simulation (the spec's `prepare_mesh`):
///
/// 1. [`repair`] (degenerate, duplicate and non-manifold faces, holes,
///    orientation) and keep the largest component;
/// 2. remesh to `target_vertices` with the chosen method —
///    `Auto` uses ACVD when the repaired surface is a closed manifold and
///    falls back to the implicit remesher when it is not or when ACVD does
///    not return a closed manifold of the same Euler characteristic;
///    `target_vertices = None` or `remesh = None` keeps the connectivity;
/// 3. [`relax_onto`] the repaired input surface (`relax_iterations`,
///    `min_quality`);
/// 4. check the orientation (signed volume > 0) and normalise:
///    `R_eq = (3V/4π)^{1/3} = 1`, volume centroid at the origin (when
///    `normalize_size`).
///
/// All the work is done in normalised coordinates, so the result does not
/// depend on the input units.
///
/// Errors: invalid options ([`PrepareError::TargetOutOfRange`],
/// [`PrepareError::InvalidOption`]); no usable face
/// ([`PrepareError::NoSurface`]); no enclosed volume
/// ([`PrepareError::NoVolume`]); a surface that repair could not close when
/// the connectivity must be kept ([`PrepareError::NotWatertight`]); an
/// explicitly requested method that fails ([`PrepareError::RemeshFailed`]).
pub fn prepare_mesh(
    mesh: &TriMesh,
    options: &PrepareOptions,
) -> Result<PreparedMesh, PrepareError> {
    options.validate()?;
    let t_all = Instant::now();
    let quality_input = QualityStats::of(mesh);

    // 1. Repair.
    let t = Instant::now();
    let (repaired, repair_report) = repair(mesh)?;
    let (repaired, components_removed) = keep_largest_component(&repaired)?;
    let topo = Topology::new(&repaired);
    let watertight_in = topo.is_watertight();
    let input_chi = topo.euler_number();
    let repair_ms = ms(t);

    // Provisional normalisation (numerics independent of the input units).
    let pre = match unit_normalization(&repaired) {
        Some((n, _)) => n,
        None => {
            let vol = dynmesh_mesh::signed_volume(&repaired);
            return Err(PrepareError::NoVolume { volume: vol });
        }
    };
    let work = apply(&pre, &repaired)?;

    // 2. Remesh.
    let t = Instant::now();
    let mut notes = Vec::new();
    let requested = options.remesh;
    let (method_used, remeshed) = match (options.target_vertices, requested) {
        (None, m) => {
            if matches!(m, RemeshMethod::Acvd | RemeshMethod::Implicit) {
                notes.push(format!(
                    "remesh='{m}' ignored: target_vertices is None, the connectivity is kept"
                ));
            }
            (RemeshMethod::None, work.clone())
        }
        (Some(tv), RemeshMethod::None) => {
            notes.push(format!(
                "target_vertices={tv} ignored: remesh='none' keeps the connectivity"
            ));
            (RemeshMethod::None, work.clone())
        }
        (Some(tv), RemeshMethod::Acvd) => (RemeshMethod::Acvd, remesh_acvd(&work, tv)?),
        (Some(tv), RemeshMethod::Implicit) => (RemeshMethod::Implicit, remesh_implicit(&work, tv)?),
        (Some(tv), RemeshMethod::Auto) => {
            if watertight_in {
                match remesh_acvd(&work, tv) {
                    Ok(m) => (RemeshMethod::Acvd, m),
                    Err(e) => {
                        notes.push(format!(
                            "auto: ACVD failed ({e}); fell back to the implicit remesher"
                        ));
                        (RemeshMethod::Implicit, remesh_implicit(&work, tv)?)
                    }
                }
            } else {
                notes.push(
                    "auto: the repaired input is not a closed manifold; used the implicit remesher"
                        .into(),
                );
                (RemeshMethod::Implicit, remesh_implicit(&work, tv)?)
            }
        }
    };
    if method_used == RemeshMethod::None && !watertight_in {
        return Err(PrepareError::NotWatertight {
            boundary_edges: topo.n_boundary_edges(),
            nonmanifold_edges: topo.n_nonmanifold_edges(),
        });
    }
    let remesh_ms = ms(t);
    let quality_remeshed = QualityStats::of(&remeshed);

    // 3. Relax onto the repaired input surface.
    let t = Instant::now();
    let proj = SurfaceProjector::new(work.vertices(), work.faces());
    let (relaxed, relax_report) = relax_onto(
        &remeshed,
        Some(&proj),
        options.relax_iterations,
        options.min_quality,
    );
    let relax_ms = ms(t);

    // 4. Orientation and normalisation.
    let mut orientation_flipped = repair_report.orientation_flipped;
    let mut out = relaxed;
    if dynmesh_mesh::signed_volume(&out) < 0.0 {
        let (v, f) = out.into_parts();
        out = TriMesh::new(v, f.into_iter().map(|t| [t[0], t[2], t[1]]).collect())?;
        orientation_flipped = !orientation_flipped;
    }
    let Some((mut post, _)) = unit_normalization(&out) else {
        return Err(PrepareError::NoVolume {
            volume: dynmesh_mesh::signed_volume(&out),
        });
    };
    let mut sim = apply(&post, &out)?;
    // One refinement pass against rounding (R_eq = 1 to ~1e-15).
    if let Some((fix, _)) = unit_normalization(&sim) {
        sim = apply(&fix, &sim)?;
        post = fix.after(&post);
    }
    let total = post.after(&pre);
    let physical_volume = 4.0 / 3.0 * PI / total.scale.powi(3);
    let (final_mesh, normalization) = if options.normalize_size {
        (sim, total)
    } else {
        (
            TriMesh::new(
                total.to_physical_units(sim.vertices()),
                sim.faces().to_vec(),
            )?,
            Normalization::identity(),
        )
    };

    let topo_out = Topology::new(&final_mesh);
    let chi = topo_out.euler_number();
    if watertight_in && chi != input_chi {
        notes.push(format!(
            "the topology changed: Euler characteristic {input_chi} -> {chi} (parts thinner than the resolution were merged or cut)"
        ));
    }
    let quality_output = QualityStats::of(&final_mesh);
    let report = PrepareReport {
        input_vertices: mesh.n_vertices(),
        input_faces: mesh.n_faces(),
        repair: repair_report,
        components_removed,
        input_euler_characteristic: input_chi,
        method_requested: requested,
        method_used,
        target_vertices: options.target_vertices,
        notes,
        output_vertices: final_mesh.n_vertices(),
        output_faces: final_mesh.n_faces(),
        quality_input,
        quality_remeshed,
        quality_output,
        quality_target_met: quality_output.min >= options.min_quality,
        relax: relax_report,
        orientation_flipped,
        watertight: topo_out.is_watertight(),
        euler_characteristic: chi,
        genus: (2 - chi) / 2,
        physical_volume,
        physical_radius: 1.0 / total.scale,
        repair_ms,
        remesh_ms,
        relax_ms,
        total_ms: ms(t_all),
    };
    Ok(PreparedMesh {
        mesh: final_mesh,
        normalization,
        report,
    })
}
