//! Named per-vertex fields.

/// The values of a point field, one entry per mesh vertex.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldData {
    /// One value per vertex (concentration, curvature, speed, …).
    Scalar(Vec<f64>),
    /// One 3-vector per vertex (velocity).
    Vector(Vec<[f64; 3]>),
}

impl FieldData {
    /// Number of vertices the field covers.
    pub fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector(v) => v.len(),
        }
    }

    /// True when the field covers no vertex.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Values per vertex: 1 or 3.
    pub fn components(&self) -> usize {
        match self {
            FieldData::Scalar(_) => 1,
            FieldData::Vector(_) => 3,
        }
    }

    /// All values, vertex-major (`x0 y0 z0 x1 …` for a vector field), without
    /// copying.
    pub fn as_flat(&self) -> &[f64] {
        match self {
            FieldData::Scalar(v) => v,
            FieldData::Vector(v) => v.as_flattened(),
        }
    }
}

/// A named field sampled at the mesh vertices, as saved with every frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PointField {
    /// The field's name: the `.npz` key and the VTP array name
    /// (`concentration`, `mean_curvature`, `velocity`, …).
    pub name: String,
    /// One value (or 3-vector) per vertex.
    pub data: FieldData,
}

impl PointField {
    /// A scalar field.
    pub fn scalar(name: impl Into<String>, values: Vec<f64>) -> Self {
        PointField { name: name.into(), data: FieldData::Scalar(values) }
    }

    /// A vector field.
    pub fn vector(name: impl Into<String>, values: Vec<[f64; 3]>) -> Self {
        PointField { name: name.into(), data: FieldData::Vector(values) }
    }

    /// Number of vertices the field covers.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// True when the field covers no vertex.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The values of a scalar field.
    pub fn as_scalar(&self) -> Option<&[f64]> {
        match &self.data {
            FieldData::Scalar(v) => Some(v),
            FieldData::Vector(_) => None,
        }
    }

    /// The values of a vector field.
    pub fn as_vector(&self) -> Option<&[[f64; 3]]> {
        match &self.data {
            FieldData::Vector(v) => Some(v),
            FieldData::Scalar(_) => None,
        }
    }

    /// Builds a field from flat vertex-major values with 1 or 3 components;
    /// `None` for another component count or a length that is not a multiple.
    pub fn from_flat(name: impl Into<String>, components: usize, values: Vec<f64>) -> Option<Self> {
        match components {
            1 => Some(PointField::scalar(name, values)),
            3 if values.chunks_exact(3).remainder().is_empty() => {
                Some(PointField::vector(name, values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()))
            }
            _ => None,
        }
    }
}
