//! # dynmesh-proto
//!
//! The gRPC messages and services of dynmesh (`dynmesh.v1`), generated at build
//! time from `proto/dynmesh/v1/*.proto` with protox + tonic-prost-build.

/// `dynmesh.v1`: sessions of the dynmesh daemon.
pub mod v1 {
    #![allow(clippy::all, missing_docs)]
    tonic::include_proto!("dynmesh.v1");
}

/// The encoded `FileDescriptorSet` of every dynmesh proto file, for server reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/dynmesh_descriptor.bin"));

impl v1::SessionState {
    /// True for the states a session never leaves: completed, failed,
    /// cancelled, interrupted (an interrupted session only moves again by an
    /// explicit resume).
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            v1::SessionState::Completed
                | v1::SessionState::Failed
                | v1::SessionState::Cancelled
                | v1::SessionState::Interrupted
        )
    }
}
