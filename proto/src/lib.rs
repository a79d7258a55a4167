//! The `cosim.v1` wire contract: generated messages and services, the encoded
//! FileDescriptorSet (for reflection and the MCAP schema), and small helpers.

pub mod v1 {
    tonic::include_proto!("cosim.v1");
}

pub use v1::*;

/// Encoded `google.protobuf.FileDescriptorSet` of `cosim.proto`.
pub const FILE_DESCRIPTOR_SET: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/cosim_descriptor.bin"));

/// Contract version spoken by this build (major * 100 + minor).
pub const CONTRACT_VERSION: u32 = ContractVersion::Current as u32;

/// Largest message either side accepts (snapshots of a million particles).
pub const MAX_MESSAGE_BYTES: usize = 512 * 1024 * 1024;

impl SolidKinematics {
    /// Number of coupling particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Checks array lengths agree, indices are in range and every value is finite.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.x.len();
        for (name, a) in [("y", &self.y), ("vx", &self.vx), ("vy", &self.vy), ("ax", &self.ax), ("ay", &self.ay), ("volume", &self.volume)] {
            if a.len() != n {
                return Err(format!("SolidKinematics.{name} has {} entries, x has {n}", a.len()));
            }
        }
        let k = self.interface_index.len();
        for (name, a) in [("normal_x", &self.normal_x), ("normal_y", &self.normal_y), ("segment_length", &self.segment_length)] {
            if a.len() != k {
                return Err(format!("SolidKinematics.{name} has {} entries, interface_index has {k}", a.len()));
            }
        }
        if let Some(&i) = self.interface_index.iter().find(|&&i| i as usize >= n) {
            return Err(format!("SolidKinematics.interface_index {i} out of range (n = {n})"));
        }
        if let Some(&i) = self.corner_index.iter().find(|&&i| i as usize >= n) {
            return Err(format!("SolidKinematics.corner_index {i} out of range (n = {n})"));
        }
        for (name, a) in [
            ("x", &self.x),
            ("y", &self.y),
            ("vx", &self.vx),
            ("vy", &self.vy),
            ("ax", &self.ax),
            ("ay", &self.ay),
            ("volume", &self.volume),
            ("normal_x", &self.normal_x),
            ("normal_y", &self.normal_y),
            ("segment_length", &self.segment_length),
        ] {
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(format!("SolidKinematics.{name}[{i}] is not finite"));
            }
        }
        Ok(())
    }
}

impl FluidLoads {
    pub fn validate(&self, n: usize) -> Result<(), String> {
        for (name, a) in [("pressure", &self.pressure), ("force_x", &self.force_x), ("force_y", &self.force_y)] {
            if a.len() != n {
                return Err(format!("FluidLoads.{name} has {} entries, expected {n} (coupling particles)", a.len()));
            }
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(format!("FluidLoads.{name}[{i}] is not finite"));
            }
        }
        Ok(())
    }
}
