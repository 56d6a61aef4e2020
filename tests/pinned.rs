//! The bits every change must keep, end to end through the `mfprc` binary: Table 1's
//! `Evaluation` at the paper's length, the Table 2 reproduce CSVs, `mfprc evolve --quick`'s
//! population digest, a basin study's rows, and the structure bodies' evaluations. Each
//! expected digest was made by the code before the procedure ran on one body type for every
//! robot (the six-bar's `Robot` and `StructureRobot` behind `mfprc_tensegrity::Body`), so a
//! refactoring that changes a trajectory fails here. The digest is FNV-1a over the bytes.
//!
//! Each channel's judging (`ShiftedNrmse::channels`, the strict class, `study.csv`'s last
//! columns) came later and adds to these files without changing a byte of the rest: the
//! digests are taken with it removed, and its presence is checked on its own.

mod support;

use std::path::Path;
use std::process::Command;

use support::{MFPRC, Scratch};

fn fnv(bytes: &[u8]) -> String {
    let h = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    format!("{h:016x}")
}

fn mfprc(args: &[&str], out: &Path) -> String {
    let output = Command::new(MFPRC)
        .args(args)
        .arg("--out")
        .arg(out)
        .env_remove("MFPRC_TOKEN")
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("mfprc runs");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "mfprc {args:?}: {stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}

/// The per-channel judging's keys, added to the evaluation's classifications and errors.
const JUDGING_KEYS: [&str; 2] = ["channels", "strict_class"];

/// `value` without [`JUDGING_KEYS`], and how many of them it had.
fn without_judging(value: &mut serde_json::Value) -> usize {
    match value {
        serde_json::Value::Object(map) => {
            let mut n = 0;
            for key in JUDGING_KEYS {
                n += usize::from(map.remove(key).is_some());
            }
            n + map.values_mut().map(without_judging).sum::<usize>()
        }
        serde_json::Value::Array(items) => items.iter_mut().map(without_judging).sum(),
        _ => 0,
    }
}

/// The digest of `summary.json`'s evaluation in `dir` without the channels' judging, and how
/// many judging keys it had.
fn evaluation_digest(dir: &Path) -> (String, usize) {
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let judged = without_judging(&mut summary["evaluation"]);
    (fnv(summary["evaluation"].to_string().as_bytes()), judged)
}

/// The per-channel columns `study.csv` ends with.
const CHANNEL_COLUMNS: usize = 15;

/// The digest of `study.csv` without its last [`CHANNEL_COLUMNS`] columns, which must be
/// the channels' (`strict_class` first) and filled on every row with a class.
fn study_digest(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    let mut kept = String::new();
    let error_a = text
        .lines()
        .next()
        .and_then(|header| header.split(',').position(|h| h == "error_a"))
        .expect("an error_a column");
    for (i, line) in text.lines().enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let (old, judged) = cells.split_at(cells.len() - CHANNEL_COLUMNS);
        if i == 0 {
            assert_eq!(judged[0], "strict_class", "{line}");
        } else if !cells[error_a].is_empty() {
            // A classified loop (its error_a cell is filled) is judged per channel too.
            assert!(judged.iter().all(|c| !c.is_empty()), "{line}");
        }
        kept.push_str(&old.join(","));
        kept.push('\n');
    }
    fnv(kept.as_bytes())
}

fn file_digest(dir: &Path, name: &str) -> String {
    fnv(&std::fs::read(dir.join(name)).unwrap())
}

#[test]
fn table_1s_evaluation_and_the_table_2_csvs_keep_their_bits() {
    let scratch = Scratch::new("pinned-table2");
    let out = scratch.path("table2");
    mfprc(&["reproduce"], &out);
    let (evaluation, judged) = evaluation_digest(&out);
    assert_eq!(
        judged, 8,
        "per closed loop: F3's error, the classification's two errors and its strict class"
    );
    let got = [
        evaluation,
        file_digest(&out, "open_loop_a.csv"),
        file_digest(&out, "open_loop_b.csv"),
        file_digest(&out, "closed_loop_a.csv"),
        file_digest(&out, "closed_loop_b.csv"),
    ];
    assert_eq!(got, TABLE2, "Table 1's evaluation, then the four CSVs");
}

#[test]
fn the_quick_evolution_and_a_basin_study_keep_their_bits() {
    let scratch = Scratch::new("pinned-evolve");
    let stdout = mfprc(&["evolve", "--quick"], &scratch.path("evolve"));
    let digest = stdout
        .lines()
        .find_map(|l| l.strip_prefix("population digest "))
        .unwrap_or_else(|| panic!("no population digest in {stdout}"));
    assert_eq!(digest, EVOLVE_QUICK);
    let basin = scratch.path("basin");
    mfprc(
        &[
            "study",
            "basin",
            "--grid",
            "4",
            "--drive-steps",
            "500",
            "--train-steps",
            "300",
            "--steps",
            "1500",
            "--workers",
            "2",
        ],
        &basin,
    );
    assert_eq!(study_digest(&basin), BASIN);
}

#[test]
fn the_structures_evaluations_keep_their_bits() {
    let scratch = Scratch::new("pinned-structures");
    let mut got = Vec::new();
    for (robot, steps) in [
        ("robots/prism4.toml", "1500"),
        ("robots/twelve-bar.toml", "600"),
    ] {
        let out = scratch.path(robot.trim_start_matches("robots/"));
        mfprc(&["reproduce", "--robot", robot, "--steps", steps], &out);
        got.push(evaluation_digest(&out).0);
    }
    assert_eq!(got, STRUCTURES, "prism4, then the twelve-bar");
}

/// `mfprc reproduce` at the paper's length: `summary.json`'s evaluation, then
/// `open_loop_a.csv`, `open_loop_b.csv`, `closed_loop_a.csv`, `closed_loop_b.csv`.
const TABLE2: [&str; 5] = [
    "1fad17158f95a3ce",
    "3c9c2bc3fb7bebae",
    "93c79bba3a321573",
    "9e53cdf89d9e438a",
    "0ab3bc5295bed237",
];
/// The population digest `mfprc evolve --quick` prints (SHA-256 of the final population).
const EVOLVE_QUICK: &str = "ae2018399e004350a21bd151f44eae1d4bfcbf397f19c11449e6946a5ea1db22";
/// A 4 x 4 basin study of short loops, its `study.csv`.
const BASIN: &str = "5f42e37749079bf3";
/// `mfprc reproduce --robot` of robots/prism4.toml (1 500 steps) and robots/twelve-bar.toml
/// (600 steps): `summary.json`'s evaluation.
const STRUCTURES: [&str; 2] = ["790c53119997e776", "3dc007a39da5e7e1"];
