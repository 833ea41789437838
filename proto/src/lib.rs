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
