//! Upgrades: a database the release before this one wrote, with an unfinished run in it
//! (`tests/fixtures/rel33-unfinished.sqlite`, made by `tests/fixtures/make-upgrade-fixture.sh`
//! with the coordinator of stop 33, SIGKILLed part way), is opened by this release, and its
//! run resumed to the digest a serial evaluation gives, every evaluation the old release
//! stored kept as it was.

mod support;

use support::*;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/rel33-unfinished.sqlite"
);
const SPEC: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/rel33-unfinished.toml"
);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_previous_releases_unfinished_run_resumes_here() {
    let scratch = Scratch::new("upgrade");
    let db = scratch.path("db.sqlite");
    std::fs::copy(FIXTURE, &db).unwrap();
    let spec = std::fs::read_to_string(SPEC).unwrap();
    let expected = reference_digest(&spec);
    let c = start_coordinator(&scratch, &db, &CoordinatorOptions::default(), "a").await;
    let mut cl = client(&c.addr, None).await;
    let run_id = 1;
    // What the old release stored, before this one evaluates anything.
    let (_, old) = results(&mut cl, run_id).await;
    assert!(
        !old.is_empty() && old.len() < 80,
        "the fixture's run is part done: {} of 80",
        old.len()
    );
    let _w = start_worker(&scratch, &c.addr, None, 2, "w");
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(
        end.population_digest, expected,
        "the serial reference's population"
    );
    let (_, all) = results(&mut cl, run_id).await;
    assert_eq!(all.len(), 80);
    for e in &old {
        let now = all
            .iter()
            .find(|a| a.candidate_id == e.candidate_id)
            .unwrap();
        assert_eq!(now, e, "kept as the old release stored it");
    }
}
