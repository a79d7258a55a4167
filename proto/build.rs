//! Compiles `cosim.proto` with protox (pure Rust, no system `protoc`) and keeps
//! the encoded FileDescriptorSet for server reflection and the MCAP schema;
//! likewise the vendored Foxglove PointCloud schema the log's view topic uses.
use prost::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=cosim.proto");
    println!("cargo:rerun-if-changed=vendor/foxglove");
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    let fds = protox::compile(["cosim.proto"], ["."])?;
    std::fs::write(out.join("cosim_descriptor.bin"), fds.encode_to_vec())?;
    tonic_prost_build::configure().compile_fds(fds)?;
    let fox = protox::compile(["foxglove/PointCloud.proto"], ["vendor"])?;
    std::fs::write(out.join("foxglove_pointcloud_descriptor.bin"), fox.encode_to_vec())?;
    tonic_prost_build::configure().build_client(false).build_server(false).compile_fds(fox)?;
    Ok(())
}
