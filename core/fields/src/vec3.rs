//! Small 3-vector helpers (those of `dynmesh-mesh`).

pub(crate) use dynmesh_mesh::vec3::{cross, dot, norm, scale, sub};
