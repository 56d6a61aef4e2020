//! Generates the gRPC code of `proto/mfprc/v1` with protox (no system `protoc`) and writes
//! the file descriptor set that server reflection serves.

use prost::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=../../proto");
    let files = [
        "mfprc/v1/common.proto",
        "mfprc/v1/coordinator.proto",
        "mfprc/v1/worker.proto",
    ];
    let fds = protox::compile(files, ["../../proto"])?;
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("mfprc_v1_descriptor.bin"), fds.encode_to_vec())?;
    tonic_prost_build::configure().compile_fds(fds)?;
    Ok(())
}
