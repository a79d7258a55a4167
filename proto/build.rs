//! Compiles `cosim.proto` with protox (pure Rust, no system `protoc`) and keeps
//! the encoded FileDescriptorSet for server reflection and the MCAP schema.
use prost::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=cosim.proto");
    let fds = protox::compile(["cosim.proto"], ["."])?;
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("cosim_descriptor.bin"), fds.encode_to_vec())?;
    tonic_prost_build::configure().compile_fds(fds)?;
    Ok(())
}
