//! Size normalisation: the affine map between the input units and the
//! simulation units (`R_eq = 1`, volume centroid at the origin).

use crate::geom::{add, scale, sub};

/// The map between physical (input) units and simulation units:
///
/// `simulated = (physical − center) · scale`, `physical = simulated / scale + center`.
///
/// `center` is the volume centroid of the prepared surface in physical units
/// and `scale = 1 / R_eq` with `R_eq = (3V/4π)^{1/3}` its equivalent-sphere
/// radius in physical units, so that the prepared mesh has `R_eq = 1`. A
/// length `ℓ` in simulation units is `ℓ / scale` physical units, an area
/// `a / scale²`, a volume `v / scale³`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalization {
    /// Simulation units per physical unit (`1 / R_eq`); positive and finite.
    pub scale: f64,
    /// Physical position of the simulation origin.
    pub center: [f64; 3],
}

impl Default for Normalization {
    fn default() -> Self {
        Self::identity()
    }
}

impl Normalization {
    /// The identity map (`scale = 1`, `center = 0`), used when
    /// `normalize_size` is false.
    pub fn identity() -> Self {
        Self {
            scale: 1.0,
            center: [0.0; 3],
        }
    }

    /// Equivalent-sphere radius of the prepared cell in physical units (`1/scale`).
    pub fn physical_radius(&self) -> f64 {
        1.0 / self.scale
    }

    /// Maps simulated positions back to physical units.
    pub fn to_physical_units(&self, vertices: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let inv = 1.0 / self.scale;
        vertices
            .iter()
            .map(|&p| add(scale(p, inv), self.center))
            .collect()
    }

    /// Maps physical positions to simulation units.
    pub fn to_simulation_units(&self, vertices: &[[f64; 3]]) -> Vec<[f64; 3]> {
        vertices
            .iter()
            .map(|&p| scale(sub(p, self.center), self.scale))
            .collect()
    }

    /// The map `self ∘ first`: applying `first` and then `self` (both
    /// physical → simulated) as a single normalisation.
    pub fn after(&self, first: &Normalization) -> Normalization {
        // ((p − c1)·s1 − c2)·s2 = (p − (c1 + c2/s1))·(s1·s2)
        Normalization {
            scale: first.scale * self.scale,
            center: add(first.center, scale(self.center, 1.0 / first.scale)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_composition() {
        let n1 = Normalization {
            scale: 2.5,
            center: [1.0, -2.0, 0.5],
        };
        let n2 = Normalization {
            scale: 0.3,
            center: [0.1, 0.2, -0.3],
        };
        let pts = vec![[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [-4.0, 5.0, 1e3]];
        let back = n1.to_physical_units(&n1.to_simulation_units(&pts));
        for (a, b) in pts.iter().zip(&back) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() <= 1e-12 * (1.0 + a[k].abs()));
            }
        }
        let c = n2.after(&n1);
        let two = n2.to_simulation_units(&n1.to_simulation_units(&pts));
        let one = c.to_simulation_units(&pts);
        for (a, b) in one.iter().zip(&two) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() <= 1e-12 * (1.0 + a[k].abs()));
            }
        }
        assert_eq!(Normalization::identity().to_simulation_units(&pts), pts);
    }
}
