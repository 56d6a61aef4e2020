//! Fingerprints the evaluation code for [`EVALUATOR_ID`](src/job.rs): the sources of the
//! robot, the reservoir pipeline, the attractor studies and the test problems, the vendored
//! rapier and Cargo.lock. Results of other code are never reused from the cache, and a
//! coordinator refuses workers with another fingerprint.
//!
//! Left out: files that plan studies for people and execute no job (`NOT_EVALUATION`), so
//! that retuning a cost estimate does not make every stored result of a paused study stale.

use std::path::Path;

use sha2::{Digest, Sha256};

/// Sources under the hashed trees that no job's result depends on: the study cost model, the
/// label order and the spectra planning decide which jobs a study holds, and each job's spec
/// (in its cache key) says everything it runs.
const NOT_EVALUATION: &[&str] = &["../attractor/src/study_plan.rs"];

fn hash_tree(h: &mut Sha256, path: &Path) -> std::io::Result<()> {
    if NOT_EVALUATION.iter().any(|p| Path::new(p) == path) {
        return Ok(());
    }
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
    Ok(())
}
