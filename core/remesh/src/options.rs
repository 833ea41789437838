//! Options of [`prepare_mesh`](crate::prepare_mesh), with the spec's defaults.

use std::fmt;
use std::str::FromStr;

use crate::error::PrepareError;

/// Smallest `target_vertices` accepted (an icosahedron has 12 vertices).
pub const MIN_TARGET_VERTICES: usize = 12;
/// Largest `target_vertices` accepted.
pub const MAX_TARGET_VERTICES: usize = 2_000_000;

/// Remeshing method (the spec's `remesh` option).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RemeshMethod {
    /// [`Acvd`](Self::Acvd) when the repaired input is a closed manifold,
    /// [`Implicit`](Self::Implicit) otherwise, or when ACVD fails to give a
    /// closed manifold of the input's Euler characteristic.
    #[default]
    Auto,
    /// Approximated centroidal Voronoi clustering ([`remesh_acvd`](crate::remesh_acvd)).
    Acvd,
    /// Inside test on a grid + marching cubes ([`remesh_implicit`](crate::remesh_implicit)).
    Implicit,
    /// Keep the connectivity (repair and relaxation only).
    None,
}

impl RemeshMethod {
    /// The spec's name of the method.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Acvd => "acvd",
            Self::Implicit => "implicit",
            Self::None => "none",
        }
    }

    /// All the names accepted by [`FromStr`].
    pub const NAMES: [&'static str; 4] = ["auto", "acvd", "implicit", "none"];
}

impl fmt::Display for RemeshMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RemeshMethod {
    type Err = PrepareError;

    /// Parses `auto`, `acvd`, `implicit` or `none` (case-insensitive,
    /// surrounding white space ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "acvd" => Ok(Self::Acvd),
            "implicit" => Ok(Self::Implicit),
            "none" => Ok(Self::None),
            _ => Err(PrepareError::UnknownMethod(s.to_string())),
        }
    }
}

/// Options of [`prepare_mesh`](crate::prepare_mesh) (the spec's
/// `prepare_mesh(target_vertices, normalize_size, remesh, relax_iterations,
/// min_quality)`).
#[derive(Debug, Clone, PartialEq)]
pub struct PrepareOptions {
    /// Number of vertices of the remeshed surface; `None` keeps the input
    /// connectivity (only repair and relaxation are applied). Between
    /// [`MIN_TARGET_VERTICES`] and [`MAX_TARGET_VERTICES`].
    pub target_vertices: Option<usize>,
    /// Rescale so that `R_eq = (3V/4π)^{1/3} = 1` and put the volume centroid
    /// at the origin. When false the result stays in the input units and the
    /// stored [`Normalization`](crate::Normalization) is the identity.
    pub normalize_size: bool,
    /// Remeshing method.
    pub remesh: RemeshMethod,
    /// Maximum number of tangential relaxation iterations.
    pub relax_iterations: usize,
    /// Targeted minimum per-face quality `q_f = 4√3A/Σ|e|²`, in `[0, 1]`;
    /// relaxation stops as soon as every face reaches it.
    pub min_quality: f64,
}

impl Default for PrepareOptions {
    /// The spec's defaults: no target, `normalize_size = true`,
    /// `remesh = 'auto'`, `relax_iterations = 60`, `min_quality = 0.3`.
    fn default() -> Self {
        Self {
            target_vertices: None,
            normalize_size: true,
            remesh: RemeshMethod::Auto,
            relax_iterations: 60,
            min_quality: 0.3,
        }
    }
}

impl PrepareOptions {
    /// The defaults with a target vertex count.
    pub fn with_target(target_vertices: usize) -> Self {
        Self {
            target_vertices: Some(target_vertices),
            ..Self::default()
        }
    }

    /// Checks the ranges of the options.
    pub fn validate(&self) -> Result<(), PrepareError> {
        if let Some(t) = self.target_vertices {
            check_target(t)?;
        }
        if !(0.0..=1.0).contains(&self.min_quality) {
            return Err(PrepareError::InvalidOption {
                name: "min_quality",
                value: self.min_quality.to_string(),
                reason: "the per-face quality lies in [0, 1] (1 = equilateral)".into(),
            });
        }
        if self.relax_iterations > 100_000 {
            return Err(PrepareError::InvalidOption {
                name: "relax_iterations",
                value: self.relax_iterations.to_string(),
                reason: "at most 100000 iterations are supported".into(),
            });
        }
        Ok(())
    }
}

pub(crate) fn check_target(t: usize) -> Result<(), PrepareError> {
    if !(MIN_TARGET_VERTICES..=MAX_TARGET_VERTICES).contains(&t) {
        return Err(PrepareError::TargetOutOfRange {
            target: t,
            min: MIN_TARGET_VERTICES,
            max: MAX_TARGET_VERTICES,
        });
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn parse_names() {
        for n in RemeshMethod::NAMES {
            let m: RemeshMethod = n.parse().unwrap();
            assert_eq!(m.name(), n);
            assert_eq!(m.to_string(), n);
        }
        assert_eq!(
            " ACVD ".parse::<RemeshMethod>().unwrap(),
            RemeshMethod::Acvd
        );
        let e = "pyacvd".parse::<RemeshMethod>().unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("\"pyacvd\"") && msg.contains("'implicit'") && msg.contains("'none'"),
            "{msg}"
        );
    }

    #[test]
    fn defaults_are_the_spec_ones() {
        let o = PrepareOptions::default();
        assert_eq!(o.target_vertices, None);
        assert!(o.normalize_size);
        assert_eq!(o.remesh, RemeshMethod::Auto);
        assert_eq!(o.relax_iterations, 60);
        assert_eq!(o.min_quality, 0.3);
        assert!(o.validate().is_ok());
    }

    #[test]
    fn validation() {
        assert!(matches!(
            PrepareOptions::with_target(5).validate(),
            Err(PrepareError::TargetOutOfRange {
                target: 5,
                min: 12,
                ..
            })
        ));
        let o = PrepareOptions {
            min_quality: 1.5,
            ..Default::default()
        };
        assert!(
            o.validate()
                .unwrap_err()
                .to_string()
                .contains("min_quality")
        );
        let o = PrepareOptions {
            min_quality: f64::NAN,
            ..Default::default()
        };
        assert!(o.validate().is_err());
    }
}
