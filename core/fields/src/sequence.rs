//! Colour transfer and the fields of a whole sequence, frame by frame.

use dynmesh_mesh::TriMesh;

use crate::FieldsError;
use crate::geometry::{FrameGeometry, bbox};
use crate::metrics::{GlobalMetrics, global_metrics_table, transition_label};
use crate::transition::{FaceDeformation, VertexFields, check_dt, check_map, transition_labelled};

/// The colours of the reference frame: each vertex's position normalised
/// to the bounding box of the mesh, `(x, y, z) ↦ ((x − x_min)/(x_max − x_min),
/// …)`, read as RGB in `[0, 1]` (an axis of zero extent gives 0.5). Smooth
/// and injective on the box, so the transferred colours show which region
/// of frame 0 every region of a later frame comes from.
pub fn reference_colors(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let (lo, hi) = bbox(mesh.vertices());
    mesh.vertices()
        .iter()
        .map(|p| {
            let mut c = [0.5; 3];
            for k in 0..3 {
                let ext = hi[k] - lo[k];
                if ext > 0.0 {
                    c[k] = ((p[k] - lo[k]) / ext).clamp(0.0, 1.0);
                }
            }
            c
        })
        .collect()
}

/// Carries colours one transition forward: `color_t[j] = color_{t-1}[p2p[j]]`.
/// `n_cur` is the vertex count of the current frame (the map's length).
pub fn transfer_colors(
    prev_colors: &[[f64; 3]],
    p2p: &[u32],
    n_cur: usize,
) -> Result<Vec<[f64; 3]>, FieldsError> {
    check_map(p2p, prev_colors.len(), n_cur, "prev → cur")?;
    Ok(p2p.iter().map(|&p| prev_colors[p as usize]).collect())
}

/// The fields of one frame of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameFields {
    /// Frame index in the sequence (0 = reference frame).
    pub frame: usize,
    /// `Δ`-colour transfer: the reference colours ([`reference_colors`] of
    /// frame 0) carried through the chain of maps, RGB in `[0, 1]`, one per
    /// vertex.
    pub color_transfer: Vec<[f64; 3]>,
    /// The scalar fields (trivial on frame 0).
    pub fields: VertexFields,
    /// Displacement from the previous frame, `u` (zero on frame 0).
    pub displacement: Vec<[f64; 3]>,
    /// Per-face deformation results (`None` on frame 0).
    pub faces: Option<FaceDeformation>,
    /// The global metrics of the transition `frame − 1 → frame` (`None` on
    /// frame 0).
    pub metrics: Option<GlobalMetrics>,
}

/// Computes a sequence frame by frame, keeping only what the next frame
/// needs (geometry, displacement and colours of the previous frame), so a
/// long sequence can be processed and written without holding every frame.
#[derive(Debug, Clone)]
pub struct PhysicsStepper {
    dt: f64,
    frame: usize,
    prev: FrameGeometry,
    prev_displacement: Option<Vec<[f64; 3]>>,
    prev_colors: Vec<[f64; 3]>,
}

impl PhysicsStepper {
    /// Starts a sequence on its reference frame (frame 0) and returns that
    /// frame's (trivial) fields. `dt` must be finite and > 0.
    pub fn new(reference: &TriMesh, dt: f64) -> Result<(Self, FrameFields), FieldsError> {
        check_dt(dt)?;
        let colors = reference_colors(reference);
        let n = reference.n_vertices();
        let frame0 = FrameFields {
            frame: 0,
            color_transfer: colors.clone(),
            fields: VertexFields::reference(n),
            displacement: vec![[0.0; 3]; n],
            faces: None,
            metrics: None,
        };
        let stepper = PhysicsStepper {
            dt,
            frame: 0,
            prev: FrameGeometry::new(reference),
            prev_displacement: None,
            prev_colors: colors,
        };
        Ok((stepper, frame0))
    }

    /// Index of the last frame pushed.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Adds the next frame, `p2p[j]` being the vertex of the previous frame
    /// matched to vertex `j` of `mesh`. On error (bad map) the stepper is left
    /// unchanged.
    pub fn step(&mut self, mesh: &TriMesh, p2p: &[u32]) -> Result<FrameFields, FieldsError> {
        let to = self.frame + 1;
        let label = transition_label(self.frame, to);
        check_map(p2p, self.prev.n_vertices(), mesh.n_vertices(), &label)?;
        let geometry = FrameGeometry::new(mesh);
        let t = transition_labelled(
            &self.prev,
            mesh,
            &geometry,
            p2p,
            self.prev_displacement.as_deref(),
            self.dt,
            &label,
        )?;
        let colors: Vec<[f64; 3]> = p2p.iter().map(|&p| self.prev_colors[p as usize]).collect();
        self.prev = geometry;
        self.prev_displacement = Some(t.displacement.clone());
        self.prev_colors = colors.clone();
        self.frame = to;
        Ok(FrameFields {
            frame: to,
            color_transfer: colors,
            fields: t.fields,
            displacement: t.displacement,
            faces: Some(t.faces),
            metrics: Some(t.metrics),
        })
    }
}

/// The fields of every frame of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalSequence {
    /// One entry per frame, frame 0 first.
    pub frames: Vec<FrameFields>,
}

impl PhysicalSequence {
    /// The global metrics, one per transition (`k → k+1` at index `k`).
    pub fn global_metrics(&self) -> Vec<GlobalMetrics> {
        self.frames.iter().filter_map(|f| f.metrics).collect()
    }

    /// The table of `global_physical_metrics.csv`.
    pub fn global_metrics_table(&self) -> dynmesh_report::Table {
        global_metrics_table(&self.global_metrics())
    }
}

/// The fields of a whole sequence: `maps[k]` is the point-to-point map of
/// the transition `k → k+1` (one entry per vertex of `meshes[k+1]`, each a
/// vertex of `meshes[k]`), so there is one map fewer than meshes. `dt` is the
/// time between consecutive frames (finite, > 0).
pub fn compute_sequence<M: AsRef<[u32]>>(
    meshes: &[TriMesh],
    maps: &[M],
    dt: f64,
) -> Result<PhysicalSequence, FieldsError> {
    let Some(first) = meshes.first() else {
        return Err(FieldsError::EmptySequence);
    };
    if maps.len() + 1 != meshes.len() {
        return Err(FieldsError::MapCount {
            n_meshes: meshes.len(),
            n_maps: maps.len(),
            expected: meshes.len() - 1,
        });
    }
    check_dt(dt)?;
    // Validate every map before computing anything.
    for (k, map) in maps.iter().enumerate() {
        let label = transition_label(k, k + 1);
        check_map(
            map.as_ref(),
            meshes[k].n_vertices(),
            meshes[k + 1].n_vertices(),
            &label,
        )?;
    }
    let (mut stepper, frame0) = PhysicsStepper::new(first, dt)?;
    let mut frames = Vec::with_capacity(meshes.len());
    frames.push(frame0);
    for (mesh, map) in meshes[1..].iter().zip(maps) {
        frames.push(stepper.step(mesh, map.as_ref())?);
    }
    Ok(PhysicalSequence { frames })
}
