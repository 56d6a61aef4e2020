//! Each vendored crate (rapier3d 0.36.1, parry3d 0.31.1) is the published one plus exactly
//! its patches in `vendor/patches/` (`CRATE-VERSION-*.patch`): applying them in reverse to
//! `vendor/CRATE` must give, file for file, the hashes of the published crate in
//! `vendor/CRATE-VERSION.sha256` (with `git apply`, which every clone has).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

fn vendor() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../vendor")
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Every file under `root`, by path relative to it, with its SHA-256.
fn hashes(root: &Path) -> BTreeMap<String, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                out.insert(rel, hex(&Sha256::digest(std::fs::read(&path).unwrap())));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_tree(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

/// The vendored crates: folder and version.
const VENDORED: [(&str, &str); 2] = [("rapier3d", "0.36.1"), ("parry3d", "0.31.1")];

fn published(name: &str, version: &str) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(vendor().join(format!("{name}-{version}.sha256"))).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (hash, path) = l.split_once("  ").expect("`HASH  PATH` lines");
            (path.to_string(), hash.to_string())
        })
        .collect()
}

/// `name`'s patches, in the order they were applied (their names' order).
fn patches(name: &str, version: &str) -> Vec<PathBuf> {
    let prefix = format!("{name}-{version}-");
    let mut patches: Vec<PathBuf> = std::fs::read_dir(vendor().join("patches"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "patch"))
        .filter(|p| {
            p.file_name()
                .is_some_and(|f| f.to_string_lossy().starts_with(&prefix))
        })
        .collect();
    patches.sort();
    assert!(!patches.is_empty(), "vendor/patches has no patch of {name}");
    patches
}

#[test]
fn every_vendored_crate_is_the_published_one_plus_its_patches() {
    for (name, version) in VENDORED {
        let dir = tempfile::tempdir().unwrap();
        let work = dir.path().join(name);
        copy_tree(&vendor().join(name), &work);
        // Reverse order: the last patch was applied last.
        for patch in patches(name, version).iter().rev() {
            let out = Command::new("git")
                .arg("apply")
                .arg("-R")
                .arg(patch)
                .current_dir(&work)
                .output()
                .expect("git runs");
            assert!(
                out.status.success(),
                "{} does not apply in reverse to vendor/{name}: {}",
                patch.file_name().unwrap().to_string_lossy(),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let restored = hashes(&work);
        let expected = published(name, version);
        let differing: Vec<&String> = expected
            .keys()
            .chain(restored.keys())
            .filter(|p| expected.get(*p) != restored.get(*p))
            .collect();
        assert!(
            differing.is_empty(),
            "vendor/{name} minus its patches differs from the published crate in: {differing:?}"
        );
        // And the patches are not empty: the vendored tree really differs where they say.
        assert_ne!(hashes(&vendor().join(name)), restored, "{name}");
    }
}

#[test]
fn every_patch_belongs_to_a_vendored_crate() {
    for entry in std::fs::read_dir(vendor().join("patches")).unwrap() {
        let file = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            VENDORED
                .iter()
                .any(|(name, version)| file.starts_with(&format!("{name}-{version}-"))),
            "vendor/patches/{file} names no vendored crate"
        );
    }
}
