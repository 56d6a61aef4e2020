//! The database file at start: a damaged one (truncated, random bytes in a page, not a
//! database at all) is refused with its path and SQLite's `integrity_check` verdict and left
//! byte for byte as it was; a sound one with runs opens and keeps them; one of a newer
//! schema version is refused naming both versions and what to do.

use std::path::Path;
use std::time::{Duration, Instant};

use mfprc_coordinator::store::{Store, StoreError, StoreOptions};
use mfprc_runs::{Job, JobResult, RunSpec};
use mfprc_scheduler::{Core, CoreConfig};

fn config() -> CoreConfig {
    CoreConfig {
        lease_timeout: Duration::from_secs(10),
        heartbeat_interval: Duration::from_secs(2),
        max_attempts: 5,
        result_cache: true,
        cache_entries: 1000,
    }
}

/// A database holding a run of 6 x 20 evaluations (several pages of rows).
fn written(path: &Path) {
    let spec = RunSpec::from_toml_str(
        "seed = 3\n[evolution]\npopulation_size = 6\ngenerations = 19\n\
         [evaluation]\nkind = \"test_problem\"\nproblem = \"zdt1\"\n",
    )
    .unwrap();
    let mut store = Store::open(path, StoreOptions::default()).unwrap();
    let t0 = Instant::now();
    let mut core = Core::new(config(), 1);
    core.submit(0, spec, String::new()).unwrap();
    store.apply(&core.drain_actions()).unwrap();
    let w = core.register(t0, "w", 6);
    loop {
        let leased = core.acquire(t0, &w, 6).unwrap();
        if leased.is_empty() {
            break;
        }
        for a in leased {
            let Job::TestProblem { genes, .. } = &a.job else {
                unreachable!()
            };
            let result = JobResult {
                objectives: mfprc_nsga2::problems::problem("zdt1", None)
                    .unwrap()
                    .evaluate(genes),
                failure: None,
                duration_s: 0.001,
                diagnostics_json: "x".repeat(200),
                unsupported: false,
            };
            core.report(t0, 0, &w, a.lease_id, result).unwrap();
        }
        store.apply(&core.drain_actions()).unwrap();
    }
    drop(store);
}

fn refused(path: &Path) -> String {
    let before = std::fs::read(path).unwrap();
    let e = Store::open(path, StoreOptions::default()).unwrap_err();
    assert!(matches!(e, StoreError::Damaged { .. }), "{e}");
    assert_eq!(
        std::fs::read(path).unwrap(),
        before,
        "the file is left as it was"
    );
    let text = e.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
    assert!(text.contains("integrity_check"), "{text}");
    text
}

#[test]
fn a_damaged_database_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let sound = dir.path().join("sound.sqlite");
    written(&sound);
    // Sound: it opens and keeps its run.
    let store = Store::open(&sound, StoreOptions::default()).unwrap();
    assert_eq!(store.load_runs().unwrap().len(), 1);
    drop(store);
    let bytes = std::fs::read(&sound).unwrap();
    let page = 4096;
    assert!(bytes.len() >= 4 * page, "{} bytes", bytes.len());

    // Truncated to half.
    let truncated = dir.path().join("truncated.sqlite");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2 / page * page]).unwrap();
    refused(&truncated);

    // Random bytes over the start of a page of rows (a table b-tree leaf, type 13): random
    // bytes inside a value alone are not what integrity_check can see.
    let scribbled = dir.path().join("scribbled.sqlite");
    let mut b = bytes.clone();
    let leaf = (1..bytes.len() / page)
        .rev()
        .find(|k| bytes[k * page] == 13)
        .expect("a table leaf page");
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    let at = leaf * page;
    for byte in &mut b[at..at + 200] {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        *byte = x as u8;
    }
    std::fs::write(&scribbled, &b).unwrap();
    refused(&scribbled);

    // Not a database at all.
    let garbage = dir.path().join("garbage.sqlite");
    std::fs::write(&garbage, vec![0x5a; 3 * page]).unwrap();
    let text = refused(&garbage);
    assert!(text.contains("not a database"), "{text}");
}

#[test]
fn a_newer_schema_version_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("newer.sqlite");
    written(&path);
    let conn = rusqlite::Connection::open(&path).unwrap();
    conn.execute(
        "UPDATE meta SET value = '7' WHERE key = 'schema_version'",
        [],
    )
    .unwrap();
    drop(conn);
    let before = std::fs::read(&path).unwrap();
    let e = Store::open(&path, StoreOptions::default()).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, StoreError::Schema { found: 7, .. }), "{text}");
    for says in [
        "schema version 7",
        "schema versions 1 to 2",
        "newer mfprc",
        "run the release that wrote it",
    ] {
        assert!(text.contains(says), "{text}");
    }
    let after = std::fs::read(&path).unwrap();
    let first = before.iter().zip(&after).position(|(a, b)| a != b);
    assert!(
        after.len() == before.len() && first.is_none(),
        "never downgraded: {} bytes became {}, first difference at {first:?}",
        before.len(),
        after.len()
    );
}
