//! The subject's catalogue end to end (`mfprc study catalog`, `--catalog DIR`): finished
//! studies numbered and the numbers kept when read back, another subject refused, and a study
//! run with `--catalog` filing its loops there, naming them by the catalogue's numbers in its
//! CSVs and figures, with its `study.csv` unchanged.

mod support;

use std::process::Command;

use support::studies::*;
use support::*;

#[test]
fn a_catalogue_numbers_the_attractors_of_several_studies_and_keeps_them() {
    let scratch = Scratch::new("catalog");
    let faces = scratch.path("faces");
    let persistence = scratch.path("persistence");
    let mut args = vec!["faces", "--faces", "1,8,19"];
    args.extend(SHORT);
    args.extend(["--out", faces.to_str().unwrap()]);
    study(&args);
    let mut args = vec!["persistence"];
    args.extend(SHORT);
    args.extend(["--out", persistence.to_str().unwrap()]);
    study(&args);
    let out = scratch.path("catalog");
    let (f, p, o) = (
        faces.to_str().unwrap(),
        persistence.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let first = study(&["catalog", "--of", f, p, "--out", o]);
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(stdout.contains("distinct attractors"), "{stdout}");
    let members = std::fs::read_to_string(out.join("members.csv")).unwrap();
    let rows: Vec<&str> = members.lines().collect();
    assert_eq!(rows[0], "study,job,id,name");
    assert_eq!(rows.len(), 1 + 3 + 2, "three faces and two trained states");
    let catalog = std::fs::read_to_string(out.join("catalog.csv")).unwrap();
    let entries = catalog.lines().count() - 1;
    assert!(entries >= 1);
    // Every loop with a result has a number among the entries.
    for row in &rows[1..] {
        let cells: Vec<&str> = row.split(',').collect();
        let id: usize = cells[2].parse().unwrap();
        assert!((1..=entries).contains(&id), "{row}");
        assert!(cells[3].starts_with(&format!("#{id} ")), "{row}");
    }
    // Read back with one of its studies again: nothing new, every number kept.
    let again = study(&["catalog", "--of", f, "--out", o]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("(0 new)"));
    assert_eq!(
        std::fs::read_to_string(out.join("catalog.csv")).unwrap(),
        catalog
    );
    // Another subject's study is refused, naming it; so is a folder that is no study.
    let other = scratch.path("other");
    study(&[
        "faces",
        "--faces",
        "2",
        "--train-steps",
        "400",
        "--steps",
        "1500",
        "--out",
        other.to_str().unwrap(),
    ]);
    for (of, says) in [
        (other.to_str().unwrap(), "a catalogue is one subject's"),
        (scratch.path("nothing").to_str().unwrap(), "nothing"),
    ] {
        let output = Command::new(MFPRC)
            .args(["study", "catalog", "--of", of, "--out", o])
            .output()
            .unwrap();
        assert!(!output.status.success());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(says), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("catalog.csv")).unwrap(),
        catalog,
        "a refused catalogue run changes nothing"
    );

    // A study run with --catalog files its loops there and names them by its numbers: the
    // same loops as `persistence`'s join the same attractors, and study.csv keeps its bytes.
    let numbered = scratch.path("persistence-numbered");
    let mut args = vec!["persistence"];
    args.extend(SHORT);
    args.extend(["--out", numbered.to_str().unwrap(), "--catalog", o]);
    let run = study(&args);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("0 new to it"), "{stdout}");
    assert_eq!(
        std::fs::read(numbered.join("study.csv")).unwrap(),
        std::fs::read(persistence.join("study.csv")).unwrap(),
        "--catalog changes no study.csv byte"
    );
    let ids_of = |study: &str| -> Vec<String> {
        std::fs::read_to_string(out.join("members.csv"))
            .unwrap()
            .lines()
            .filter(|l| l.starts_with(&format!("{study},")))
            .map(|l| l.split(',').nth(2).unwrap().to_string())
            .collect()
    };
    let filed = std::fs::read_to_string(numbered.join("catalog-ids.csv")).unwrap();
    let rows: Vec<&str> = filed.lines().collect();
    assert_eq!(rows[0], "job,attractor,id,name");
    let ids: Vec<String> = rows[1..]
        .iter()
        .map(|l| l.split(',').nth(2).unwrap().to_string())
        .collect();
    assert_eq!(
        ids,
        ids_of(p),
        "the numbers `catalog --of` gave the same loops"
    );
    assert_eq!(ids_of(numbered.to_str().unwrap()), ids);
    let svg = std::fs::read_to_string(numbered.join("persistence_outputs.svg")).unwrap();
    // At the end of a row title's text: a colour such as `#1F77B4` would match a bare `#1`.
    assert!(
        svg.contains(&format!(" #{}\n</text>", ids[0])),
        "the figure names the number"
    );
    // Another subject's study is refused before its jobs run, and the catalogue is unchanged.
    let before = std::fs::read_to_string(out.join("catalog.json")).unwrap();
    let output = Command::new(MFPRC)
        .args(["study", "faces", "--faces", "2", "--train-steps", "400"])
        .args(["--steps", "1500", "--catalog", o, "--out"])
        .arg(scratch.path("other-numbered"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("a catalogue is one subject's"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!scratch.path("other-numbered/study.csv").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("catalog.json")).unwrap(),
        before
    );
}
