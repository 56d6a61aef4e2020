//! Generates the gRPC code of `proto/mfprc/v1` with protox (no system `protoc`), writes
//! the file descriptor set that server reflection serves, and fingerprints the evaluation
//! code (the sources of the robot, the reservoir pipeline, the attractor studies and the test problems, and
//! Cargo.lock) for the result cache's evaluator id.

use std::path::Path;

use prost::Message;
use sha2::{Digest, Sha256};

fn hash_tree(h: &mut Sha256, path: &Path) -> std::io::Result<()> {
    if path.is_dir() {
        let mut entries: Vec<_> = std::fs::read_dir(path)?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .collect();
        entries.sort();
        for e in entries {
            hash_tree(h, &e)?;
        }
    } else if path.extension().is_some_and(|e| e == "rs") || path.ends_with("Cargo.lock") {
        h.update(path.to_string_lossy().as_bytes());
        h.update(std::fs::read(path)?);
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=../../proto");
    let mut h = Sha256::new();
    for p in [
        "../tensegrity/src",
        "../reservoir/src",
        "../attractor/src",
        "../nsga2/src/problems.rs",
        "../../Cargo.lock",
        "../../vendor",
    ] {
        println!("cargo:rerun-if-changed={p}");
        hash_tree(&mut h, Path::new(p))?;
    }
    let digest = h.finalize();
    let hex: String = digest[..8].iter().map(|b| format!("{b:02x}")).collect();
    println!("cargo:rustc-env=MFPRC_EVALUATOR_FINGERPRINT={hex}");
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
