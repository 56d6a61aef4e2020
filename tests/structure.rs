//! `mfprc structure` on the shipped bodies (issue 23): each robot file's [structure] is
//! checked, its form found and drawn; a bad one is refused naming the field; and the
//! simulation commands refuse a body they cannot build yet, saying so.

use std::process::Command;

const MFPRC: &str = env!("CARGO_BIN_EXE_mfprc");

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mfprc-structure-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_shipped_bodies_find_their_forms_and_draw_them() {
    let root = env!("CARGO_MANIFEST_DIR").to_string() + "/../..";
    for (file, faces) in [("robots/prism3.toml", 8), ("robots/prism4.toml", 12)] {
        let out = scratch(file.trim_start_matches("robots/"));
        let done = Command::new(MFPRC)
            .current_dir(&root)
            .args(["structure", file, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&done.stdout);
        assert!(
            done.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&done.stderr)
        );
        assert!(
            stdout.contains(&format!("faces              {faces} ")),
            "{stdout}"
        );
        let form: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("form.json")).unwrap()).unwrap();
        assert_eq!(form["faces"].as_array().unwrap().len(), faces);
        assert!(
            form["cable_tensions"]
                .as_array()
                .unwrap()
                .iter()
                .all(|t| t.as_f64().unwrap() > 0.0)
        );
        for figure in ["structure.png", "structure.svg"] {
            assert!(
                std::fs::metadata(out.join(figure)).unwrap().len() > 5_000,
                "{figure}"
            );
        }
        // The simulation does not build these bodies yet, and says so instead of misreading them.
        let done = Command::new(MFPRC)
            .current_dir(&root)
            .args(["simulate", "--steps", "10", "--robot", file, "--out"])
            .arg(out.join("x.csv"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains("has a [structure] of its own"), "{stderr}");
    }
}

#[test]
fn a_bad_structure_is_refused_naming_the_field() {
    let out = scratch("bad");
    let file = out.join("bad.toml");
    std::fs::write(
        &file,
        "[structure]\nbars = [{ nodes = [0, 1] }, { nodes = [2, 3] }, { nodes = [4, 5] }]\n\
         cables = [{ nodes = [0, 0] }]\nactuators = [{ nodes = [0, 3] }]\n",
    )
    .unwrap();
    let done = Command::new(MFPRC)
        .arg("structure")
        .arg(&file)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("`structure.cables[0].nodes` joins node 0 to itself"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}
