//! The constitutive model (`ActiveSurfaceConstitutiveModel`), the numerical
//! settings (`SimulationConfig`), the presets, and how they are merged from
//! a loosely typed map (a YAML or JSON `params:` block).
//!
//! Units are the simulation units of the spec: lengths in `R_eq`, tensions
//! and 2-D moduli in the reference tension `γ`, time in `ξ R_eq² / γ`.
//! Curvature convention: a sphere of radius `R` has `H = 1/R > 0` and the
//! trace of the curvature tensor is `C = 2H`; `C0` is a spontaneous value of
//! that trace.

use serde::Serialize;
use serde_json::{Map, Value};

use crate::LabError;

/// How the enclosed volume is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VolumeConstraint {
    /// The pressure is the exact multiplier that removes a fraction
    /// `volume_relaxation` of the volume error per step.
    Lagrange,
    /// `p = −k_V (V − V0) / V0`.
    Penalty,
    /// No pressure.
    None,
}

impl VolumeConstraint {
    /// Parses `lagrange`, `penalty` or `none`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "lagrange" => Some(Self::Lagrange),
            "penalty" => Some(Self::Penalty),
            "none" => Some(Self::None),
            _ => None,
        }
    }

    /// The spec's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Lagrange => "lagrange",
            Self::Penalty => "penalty",
            Self::None => "none",
        }
    }
}

/// Every coefficient of the active-surface model, with the spec's names
/// (serialised as in `params.json`) and defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstitutiveParams {
    /// Bending rigidity κ (tension · length²).
    pub kappa_b: f64,
    /// Gaussian modulus κ_g (energy bookkeeping only on closed surfaces).
    pub kappa_g: f64,
    /// Passive tension γ_H.
    pub gamma_0: f64,
    /// Spontaneous curvature of the trace `2H` (a sphere of radius R has 2/R).
    #[serde(rename = "C0")]
    pub c0: f64,
    /// Active isotropic tension ζ (> 0 contractile), multiplies φ(c).
    pub zeta: f64,
    /// Active torque ζ_c: `b = κ C0 − ζ_c φ`.
    pub zeta_c: f64,
    /// Tension–curvature coupling ζ' (non-variational).
    pub zeta_prime: f64,
    /// Anisotropic tension ζ̃ (acts where the principal curvatures differ).
    pub zeta_tilde: f64,
    /// Active correction ζ̃_c to the rigidity.
    pub zeta_c_tilde: f64,
    /// Active correction ζ'_c to the rigidity.
    pub zeta_c_prime: f64,
    /// Friction ξ with the medium per unit area (> 0; sets the time unit).
    pub eta_drag: f64,
    /// Surface shear viscosity η (implicit Laplacian damping of the velocity).
    pub eta_s: f64,
    /// Volume constraint mode.
    pub volume_constraint: VolumeConstraint,
    /// Penalty stiffness of the volume (`penalty` mode).
    #[serde(rename = "kV")]
    pub k_v: f64,
    /// Area penalty k_A, an extra isotropic tension `k_A (A − A0)/A0`.
    #[serde(rename = "kA")]
    pub k_a: f64,
    /// Surface diffusion of `c` (length² / time).
    #[serde(rename = "D_chem")]
    pub d_chem: f64,
    /// Turnover rate of `c` toward `c_eq` (1 / time).
    pub k_turn: f64,
    /// Saturation density of the drive `φ(c) = c / (1 + c/c_sat)` (∞ = linear).
    pub c_saturation: f64,
    /// 2-D shear/stretch modulus of the edge springs.
    #[serde(rename = "E_shear")]
    pub e_shear: f64,
    /// Local area modulus of the per-triangle rest areas.
    #[serde(rename = "E_area")]
    pub e_area: f64,
    /// Use the (smoothed) input curvature as the spontaneous-curvature field.
    pub curvature_memory: bool,
    /// Remodelling time τ of the reference configuration (∞ = elastic).
    pub tau_remodel: f64,
}

impl Default for ConstitutiveParams {
    fn default() -> Self {
        Self {
            kappa_b: 1.0,
            kappa_g: 0.0,
            gamma_0: 0.5,
            c0: 0.0,
            zeta: 0.0,
            zeta_c: 0.0,
            zeta_prime: 0.0,
            zeta_tilde: 0.0,
            zeta_c_tilde: 0.0,
            zeta_c_prime: 0.0,
            eta_drag: 1.0,
            eta_s: 0.0,
            volume_constraint: VolumeConstraint::Lagrange,
            k_v: 10.0,
            k_a: 0.0,
            d_chem: 0.0,
            k_turn: 0.0,
            c_saturation: f64::INFINITY,
            e_shear: 0.0,
            e_area: 0.0,
            curvature_memory: false,
            tau_remodel: f64::INFINITY,
        }
    }
}

/// Names of the fluid presets (`PRESETS`).
pub const FLUID_PRESETS: [&str; 7] = [
    "passive_relaxation",
    "cortical_contraction",
    "active_buckling",
    "polar_protrusion",
    "cytokinesis_ring",
    "active_torque_folding",
    "curvature_tension_instability",
];

/// Names of the viscoelastic cell presets (`CELL_PRESETS`).
pub const CELL_PRESETS: [&str; 6] = [
    "cell_passive",
    "cell_contraction",
    "cell_ring",
    "cell_protrusion",
    "cell_torque_folding",
    "cell_buckling",
];

/// `CELL_SHELL`: the shell that keeps an input cell shape
/// (`E_shear = 3, E_area = 3`, curvature memory, `τ = 5`).
pub fn cell_shell() -> Vec<(&'static str, Value)> {
    vec![
        ("E_shear", Value::from(3.0)),
        ("E_area", Value::from(3.0)),
        ("curvature_memory", Value::from(true)),
        ("tau_remodel", Value::from(5.0)),
    ]
}

/// The overrides a preset applies to the defaults, or `None` for an
/// unknown name. The spec names the presets but not their numbers; the
/// values below are dynmesh's calibration (κ ≈ 0.01–0.05 as the spec says
/// for real cells) and are recorded in every `params.json`.
pub fn preset(name: &str) -> Option<Vec<(&'static str, Value)>> {
    let v = |x: f64| Value::from(x);
    let fluid = |name: &str| -> Option<Vec<(&'static str, Value)>> {
        Some(match name {
            "passive_relaxation" => vec![("kappa_b", v(0.05)), ("gamma_0", v(0.5))],
            // Contractile cortex: myosin pulls the surface toward high c.
            "cortical_contraction" => vec![
                ("kappa_b", v(0.02)),
                ("gamma_0", v(0.5)),
                ("zeta", v(1.0)),
                ("k_turn", v(0.5)),
                ("D_chem", v(0.01)),
                ("c_saturation", v(5.0)),
            ],
            // ζφ < −γ_H: negative effective tension, buckling (Eq. 57).
            "active_buckling" => vec![
                ("kappa_b", v(0.01)),
                ("gamma_0", v(0.2)),
                ("zeta", v(-0.6)),
                ("k_turn", v(1.0)),
            ],
            // A cap of low tension protrudes under the cell's pressure.
            "polar_protrusion" => vec![
                ("kappa_b", v(0.02)),
                ("gamma_0", v(0.5)),
                ("zeta", v(-0.4)),
                ("k_turn", v(0.5)),
                ("D_chem", v(0.005)),
            ],
            // A contractile equatorial ring (furrow).
            "cytokinesis_ring" => vec![
                ("kappa_b", v(0.02)),
                ("gamma_0", v(0.3)),
                ("zeta", v(3.0)),
                ("k_turn", v(1.0)),
                ("D_chem", v(0.002)),
                ("c_saturation", v(3.0)),
            ],
            // Active torque: b = κC0 − ζ_c φ bends the surface where c is high.
            "active_torque_folding" => vec![
                ("kappa_b", v(0.05)),
                ("gamma_0", v(0.3)),
                ("zeta_c", v(0.5)),
                ("k_turn", v(0.5)),
            ],
            // κ_eff < 0 where c is high (bounded by 1e-3 κ): Eq. 58.
            "curvature_tension_instability" => vec![
                ("kappa_b", v(0.02)),
                ("gamma_0", v(0.3)),
                ("zeta_c_tilde", v(-0.03)),
                ("zeta_prime", v(0.05)),
                ("k_turn", v(0.5)),
            ],
            _ => return None,
        })
    };
    if let Some(p) = fluid(name) {
        return Some(p);
    }
    let base = match name {
        "cell_passive" => "passive_relaxation",
        "cell_contraction" => "cortical_contraction",
        "cell_ring" => "cytokinesis_ring",
        "cell_protrusion" => "polar_protrusion",
        "cell_torque_folding" => "active_torque_folding",
        "cell_buckling" => "active_buckling",
        _ => return None,
    };
    let mut p = fluid(base)?;
    p.extend(cell_shell());
    match name {
        // The ring needs τ shorter than the furrowing (spec: τ = 0.5).
        "cell_ring" => p.push(("tau_remodel", v(0.5))),
        // A softer shell so that the cell can buckle.
        "cell_buckling" => {
            p.push(("E_shear", v(0.5)));
            p.push(("E_area", v(0.5)));
        }
        _ => {}
    }
    Some(p)
}

/// Reads a float that may be written as a number or as `inf`/`-inf`/`.inf`.
fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => match s.trim().to_ascii_lowercase().as_str() {
            "inf" | ".inf" | "+inf" | "infinity" => Some(f64::INFINITY),
            "-inf" | "-.inf" | "-infinity" => Some(f64::NEG_INFINITY),
            other => other.parse().ok(),
        },
        _ => None,
    }
}

fn bad(field: &str, expected: &str, got: &Value) -> LabError {
    LabError::InvalidParameter { field: field.to_string(), message: format!("expected {expected}, got {got}") }
}

impl ConstitutiveParams {
    /// Builds the parameters from an optional preset and overrides (the
    /// overrides win). Unknown keys are ignored and returned as warnings.
    ///
    /// Errors: an unknown preset (the message lists the valid ones), a value
    /// of the wrong type, `eta_drag ≤ 0`, negative moduli or times.
    pub fn from_preset(
        preset_name: Option<&str>,
        overrides: &Map<String, Value>,
    ) -> Result<(Self, Vec<String>), LabError> {
        let mut p = Self::default();
        let mut warnings = Vec::new();
        if let Some(name) = preset_name {
            let Some(values) = preset(name) else {
                return Err(LabError::InvalidParameter {
                    field: "preset".into(),
                    message: format!(
                        "unknown preset '{name}'; valid: {}, {}",
                        FLUID_PRESETS.join(", "),
                        CELL_PRESETS.join(", ")
                    ),
                });
            };
            for (k, v) in values {
                p.set(k, &v)?;
            }
        }
        for (k, v) in overrides {
            if !p.set(k, v)? {
                warnings.push(format!("unknown constitutive parameter '{k}' ignored"));
            }
        }
        p.validate()?;
        Ok((p, warnings))
    }

    /// Sets one parameter by its spec name; `Ok(false)` for an unknown name.
    pub fn set(&mut self, key: &str, v: &Value) -> Result<bool, LabError> {
        let num = |v: &Value| as_f64(v).ok_or_else(|| bad(key, "a number", v));
        match key {
            "kappa_b" => self.kappa_b = num(v)?,
            "kappa_g" => self.kappa_g = num(v)?,
            "gamma_0" => self.gamma_0 = num(v)?,
            "C0" => self.c0 = num(v)?,
            "zeta" => self.zeta = num(v)?,
            "zeta_c" => self.zeta_c = num(v)?,
            "zeta_prime" => self.zeta_prime = num(v)?,
            "zeta_tilde" => self.zeta_tilde = num(v)?,
            "zeta_c_tilde" => self.zeta_c_tilde = num(v)?,
            "zeta_c_prime" => self.zeta_c_prime = num(v)?,
            "eta_drag" => self.eta_drag = num(v)?,
            "eta_s" => self.eta_s = num(v)?,
            "kV" => self.k_v = num(v)?,
            "kA" => self.k_a = num(v)?,
            "D_chem" => self.d_chem = num(v)?,
            "k_turn" => self.k_turn = num(v)?,
            "c_saturation" => self.c_saturation = num(v)?,
            "E_shear" => self.e_shear = num(v)?,
            "E_area" => self.e_area = num(v)?,
            "tau_remodel" => self.tau_remodel = num(v)?,
            "curvature_memory" => {
                self.curvature_memory = v.as_bool().ok_or_else(|| bad(key, "true or false", v))?
            }
            "volume_constraint" => {
                let s = v.as_str().ok_or_else(|| bad(key, "'lagrange', 'penalty' or 'none'", v))?;
                self.volume_constraint = VolumeConstraint::parse(s)
                    .ok_or_else(|| bad(key, "'lagrange', 'penalty' or 'none'", v))?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Checks the ranges the model needs.
    pub fn validate(&self) -> Result<(), LabError> {
        let check = |ok: bool, field: &str, msg: &str| {
            if ok {
                Ok(())
            } else {
                Err(LabError::InvalidParameter { field: field.into(), message: msg.into() })
            }
        };
        let finite = [
            ("kappa_b", self.kappa_b),
            ("kappa_g", self.kappa_g),
            ("gamma_0", self.gamma_0),
            ("C0", self.c0),
            ("zeta", self.zeta),
            ("zeta_c", self.zeta_c),
            ("zeta_prime", self.zeta_prime),
            ("zeta_tilde", self.zeta_tilde),
            ("zeta_c_tilde", self.zeta_c_tilde),
            ("zeta_c_prime", self.zeta_c_prime),
            ("eta_drag", self.eta_drag),
            ("eta_s", self.eta_s),
            ("kV", self.k_v),
            ("kA", self.k_a),
            ("D_chem", self.d_chem),
            ("k_turn", self.k_turn),
            ("E_shear", self.e_shear),
            ("E_area", self.e_area),
        ];
        for (name, x) in finite {
            check(x.is_finite(), name, "must be finite")?;
        }
        check(self.eta_drag > 0.0, "eta_drag", "the friction must be > 0 (it sets the time scale)")?;
        check(self.kappa_b >= 0.0, "kappa_b", "must be ≥ 0")?;
        for (name, x) in [
            ("eta_s", self.eta_s),
            ("kV", self.k_v),
            ("kA", self.k_a),
            ("D_chem", self.d_chem),
            ("k_turn", self.k_turn),
            ("E_shear", self.e_shear),
            ("E_area", self.e_area),
        ] {
            check(x >= 0.0, name, "must be ≥ 0")?;
        }
        check(self.c_saturation > 0.0, "c_saturation", "must be > 0 (inf = linear drive)")?;
        check(self.tau_remodel > 0.0, "tau_remodel", "must be > 0 (inf = permanently elastic)")?;
        Ok(())
    }

    /// The saturating drive `φ(c) = c / (1 + c/c_sat)` (`c` for `c_sat = ∞`).
    pub fn drive(&self, c: f64) -> f64 {
        if self.c_saturation.is_finite() { c / (1.0 + c / self.c_saturation) } else { c }
    }

    /// Whether the elastic shell terms are on.
    pub fn has_shell(&self) -> bool {
        self.e_shear > 0.0 || self.e_area > 0.0 || self.curvature_memory
    }
}

/// The `gpu` setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GpuMode {
    Auto,
    On,
    Off,
}

/// Numerical settings (`SimulationConfig`) with the spec's defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationConfig {
    /// Maximum vertex displacement per step in robust short edges.
    pub cfl: f64,
    /// Weight θ of the semi-implicit tension/bending/elastic operators.
    pub stabilization: f64,
    /// Tangential Laplacian relaxation λ per step (0 disables the ALE).
    pub regularize_mesh: f64,
    /// Minimum triangle quality below which extra relaxation passes run.
    pub quality_threshold: f64,
    /// Maximum number of relaxation passes per step.
    pub max_regularize_passes: usize,
    /// Allow tangential (cortical) motion of the vertices.
    pub tangential_flow: bool,
    /// Optional clip of the force-density magnitude.
    pub max_force: Option<f64>,
    /// Fraction α of the volume error removed per step (`lagrange`).
    pub volume_relaxation: f64,
    /// Smallest admissible time step; reaching it stops the experiment.
    pub min_dt: f64,
    /// Store the point fields with every frame.
    pub store_fields: bool,
    /// Smoothing length of the reference curvature, in mean edges.
    pub curvature_memory_smoothing: f64,
    /// Compute backend of the sparse solves.
    pub gpu: GpuMode,
    /// Mesh size above which `auto` would engage a GPU.
    pub gpu_min_vertices: usize,
    /// Bisect edges longer than this times the initial mean edge (0 = off).
    pub refine_ratio: f64,
    /// Check for refinement every this many steps.
    pub refine_every: usize,
    /// Bisection passes per check.
    pub max_refine_passes: usize,
    /// Never exceed this times the initial vertex count.
    pub max_vertex_factor: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            cfl: 0.2,
            stabilization: 1.0,
            regularize_mesh: 0.1,
            quality_threshold: 0.3,
            max_regularize_passes: 10,
            tangential_flow: true,
            max_force: None,
            volume_relaxation: 1.0,
            min_dt: 1e-8,
            store_fields: true,
            curvature_memory_smoothing: 1.0,
            gpu: GpuMode::Auto,
            gpu_min_vertices: 8000,
            refine_ratio: 0.0,
            refine_every: 1,
            max_refine_passes: 3,
            max_vertex_factor: 3.0,
        }
    }
}

impl SimulationConfig {
    /// Builds a config from the defaults and a map of overrides; unknown
    /// keys are returned as warnings. Errors name the field.
    pub fn from_map(map: &Map<String, Value>) -> Result<(Self, Vec<String>), LabError> {
        let mut c = Self::default();
        let mut warnings = Vec::new();
        for (key, v) in map {
            let num = || as_f64(v).ok_or_else(|| bad(key, "a number", v));
            let int = || {
                v.as_u64().map(|x| x as usize).ok_or_else(|| bad(key, "a non-negative integer", v))
            };
            let boolean = || v.as_bool().ok_or_else(|| bad(key, "true or false", v));
            match key.as_str() {
                "cfl" => c.cfl = num()?,
                "stabilization" => c.stabilization = num()?,
                "regularize_mesh" => c.regularize_mesh = num()?,
                "quality_threshold" => c.quality_threshold = num()?,
                "max_regularize_passes" => c.max_regularize_passes = int()?,
                "tangential_flow" => c.tangential_flow = boolean()?,
                "max_force" => c.max_force = if v.is_null() { None } else { Some(num()?) },
                "volume_relaxation" => c.volume_relaxation = num()?,
                "min_dt" => c.min_dt = num()?,
                "store_fields" => c.store_fields = boolean()?,
                "curvature_memory_smoothing" => c.curvature_memory_smoothing = num()?,
                "gpu" => {
                    c.gpu = match v.as_str() {
                        Some("auto") => GpuMode::Auto,
                        Some("on") => GpuMode::On,
                        Some("off") => GpuMode::Off,
                        _ => return Err(bad(key, "'auto', 'on' or 'off'", v)),
                    }
                }
                "gpu_min_vertices" => c.gpu_min_vertices = int()?,
                "refine_ratio" => c.refine_ratio = num()?,
                "refine_every" => c.refine_every = int()?,
                "max_refine_passes" => c.max_refine_passes = int()?,
                "max_vertex_factor" => c.max_vertex_factor = num()?,
                _ => warnings.push(format!("unknown simulation setting '{key}' ignored")),
            }
        }
        c.validate()?;
        Ok((c, warnings))
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), LabError> {
        let check = |ok: bool, field: &str, msg: &str| {
            if ok {
                Ok(())
            } else {
                Err(LabError::InvalidParameter { field: field.into(), message: msg.into() })
            }
        };
        check(self.cfl.is_finite() && self.cfl > 0.0, "cfl", "must be > 0")?;
        check(self.stabilization.is_finite() && self.stabilization >= 0.0, "stabilization", "must be ≥ 0")?;
        check(
            self.regularize_mesh.is_finite() && (0.0..=1.0).contains(&self.regularize_mesh),
            "regularize_mesh",
            "must be in [0, 1]",
        )?;
        check((0.0..=1.0).contains(&self.quality_threshold), "quality_threshold", "must be in [0, 1]")?;
        check(
            self.max_force.is_none_or(|f| f.is_finite() && f > 0.0),
            "max_force",
            "must be > 0 or null",
        )?;
        check(
            self.volume_relaxation.is_finite() && self.volume_relaxation >= 0.0,
            "volume_relaxation",
            "must be ≥ 0",
        )?;
        check(self.min_dt.is_finite() && self.min_dt > 0.0, "min_dt", "must be > 0")?;
        check(
            self.curvature_memory_smoothing.is_finite() && self.curvature_memory_smoothing >= 0.0,
            "curvature_memory_smoothing",
            "must be ≥ 0",
        )?;
        check(
            self.refine_ratio == 0.0 || (self.refine_ratio.is_finite() && self.refine_ratio > 1.0),
            "refine_ratio",
            "must be 0 (off) or > 1",
        )?;
        check(self.refine_every >= 1, "refine_every", "must be ≥ 1")?;
        check(
            self.max_vertex_factor.is_finite() && self.max_vertex_factor >= 1.0,
            "max_vertex_factor",
            "must be ≥ 1",
        )?;
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_spec_values() {
        let p = ConstitutiveParams::default();
        assert_eq!((p.kappa_b, p.gamma_0, p.eta_drag, p.k_v), (1.0, 0.5, 1.0, 10.0));
        assert!(p.c_saturation.is_infinite() && p.tau_remodel.is_infinite());
        assert_eq!(p.volume_constraint, VolumeConstraint::Lagrange);
        let c = SimulationConfig::default();
        assert_eq!((c.cfl, c.stabilization, c.regularize_mesh, c.min_dt), (0.2, 1.0, 0.1, 1e-8));
        assert_eq!((c.gpu_min_vertices, c.max_refine_passes), (8000, 3));
    }

    #[test]
    fn every_preset_resolves_and_cells_carry_the_shell() {
        for name in FLUID_PRESETS.iter().chain(CELL_PRESETS.iter()) {
            let (p, w) = ConstitutiveParams::from_preset(Some(name), &Map::new()).unwrap();
            assert!(w.is_empty());
            assert_eq!(p.has_shell(), name.starts_with("cell_"), "{name}");
        }
        let (ring, _) = ConstitutiveParams::from_preset(Some("cell_ring"), &Map::new()).unwrap();
        assert_eq!(ring.tau_remodel, 0.5);
        let (buck, _) = ConstitutiveParams::from_preset(Some("cell_buckling"), &Map::new()).unwrap();
        assert_eq!(buck.e_shear, 0.5);
        let (cc, _) = ConstitutiveParams::from_preset(Some("cell_contraction"), &Map::new()).unwrap();
        assert_eq!((cc.e_shear, cc.tau_remodel, cc.zeta), (3.0, 5.0, 1.0));
    }

    #[test]
    fn overrides_win_unknown_keys_warn_and_bad_values_name_the_field() {
        let mut o = Map::new();
        o.insert("zeta".into(), Value::from(2.5));
        o.insert("tau_remodel".into(), Value::from("inf"));
        o.insert("not_a_param".into(), Value::from(1));
        let (p, w) = ConstitutiveParams::from_preset(Some("cell_contraction"), &o).unwrap();
        assert_eq!(p.zeta, 2.5);
        assert!(p.tau_remodel.is_infinite());
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("not_a_param"));
        let mut o = Map::new();
        o.insert("eta_drag".into(), Value::from(0.0));
        let e = ConstitutiveParams::from_preset(None, &o).unwrap_err();
        assert!(e.to_string().contains("eta_drag"), "{e}");
        let mut o = Map::new();
        o.insert("kappa_b".into(), Value::from("stiff"));
        assert!(ConstitutiveParams::from_preset(None, &o).unwrap_err().to_string().contains("kappa_b"));
        let e = ConstitutiveParams::from_preset(Some("nope"), &Map::new()).unwrap_err();
        assert!(e.to_string().contains("cell_contraction"));
    }

    #[test]
    fn drive_saturates() {
        let mut p = ConstitutiveParams::default();
        assert_eq!(p.drive(2.0), 2.0);
        p.c_saturation = 1.0;
        assert!((p.drive(1.0) - 0.5).abs() < 1e-15);
        assert!(p.drive(1e9) < 1.0);
    }

    #[test]
    fn config_overrides_and_errors() {
        let mut m = Map::new();
        m.insert("cfl".into(), Value::from(0.1));
        m.insert("gpu".into(), Value::from("off"));
        m.insert("wobble".into(), Value::from(1));
        let (c, w) = SimulationConfig::from_map(&m).unwrap();
        assert_eq!((c.cfl, c.gpu), (0.1, GpuMode::Off));
        assert_eq!(w.len(), 1);
        let mut m = Map::new();
        m.insert("refine_ratio".into(), Value::from(0.5));
        assert!(SimulationConfig::from_map(&m).unwrap_err().to_string().contains("refine_ratio"));
    }
}
