//! The coordinator's database on bad disks, with real processes: a damaged database file
//! (truncated, scribbled over) is refused at start with its path and SQLite's
//! `integrity_check` verdict and never overwritten; on a read-only filesystem it is refused
//! naming the path; on a small filesystem that fills up mid-run the coordinator stops
//! answering (health NOT_SERVING), logs one clear error, keeps what it committed, carries on
//! by itself once space is freed, and after a restart nothing is lost. The filesystem cases
//! mount a tmpfs, which needs root; without it they print why and pass.

mod support;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use support::*;
use tonic_health::pb::health_check_response::ServingStatus;

/// A tmpfs mounted for the test, unmounted when dropped.
struct Mount(PathBuf);

impl Mount {
    /// Mounts a tmpfs of `size` (`4m`) on `dir`; the reason when it cannot.
    fn tmpfs(dir: &Path, size: &str) -> Result<Mount, String> {
        std::fs::create_dir_all(dir).unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "mount -t tmpfs failed ({}): mounting a small filesystem needs root",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        Ok(Mount(dir.to_path_buf()))
    }

    fn remount(&self, options: &str) {
        let ok = Command::new("mount")
            .args(["-o", &format!("remount,{options}")])
            .arg(&self.0)
            .status()
            .unwrap()
            .success();
        assert!(ok, "remount {options}");
    }
}

/// A tmpfs on `dir`, or none after saying why the test is skipped.
fn tmpfs_or_skip(dir: &Path, size: &str) -> Option<Mount> {
    Mount::tmpfs(dir, size)
        .map_err(|why| eprintln!("skipped: {why}"))
        .ok()
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

/// Starts a coordinator on `db` expecting it to refuse; its exit status and stderr.
fn refused_start(db: &Path) -> String {
    let out = Command::new(COORDINATOR)
        .args(["--listen", "127.0.0.1:0", "--database"])
        .arg(db)
        .env("RUST_BACKTRACE", "1")
        .env_remove("MFPRC_TOKEN")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("stack backtrace"), "{stderr}");
    assert!(stderr.contains(&db.display().to_string()), "{stderr}");
    stderr
}

/// A database with a finished run in it, written by a real coordinator and workers.
async fn sound_database(scratch: &Scratch, db: &Path, tag: &str) {
    let spec = test_problem_spec("zdt1", 8, 9, 2, 0);
    let c = start_coordinator(scratch, db, &CoordinatorOptions::default(), tag).await;
    let _w = start_worker(scratch, &c.addr, None, 4, &format!("{tag}-w"));
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    let mut c = c;
    assert!(
        c.proc.terminate(Duration::from_secs(10)),
        "stops on SIGTERM"
    );
}

async fn health(addr: &str) -> Option<ServingStatus> {
    let channel = mfprc_proto::client::endpoint(addr, None)
        .unwrap()
        .connect()
        .await
        .ok()?;
    let mut h = tonic_health::pb::health_client::HealthClient::new(channel);
    let r = tokio::time::timeout(
        Duration::from_secs(5),
        h.check(tonic_health::pb::HealthCheckRequest {
            service: String::new(),
        }),
    )
    .await
    .ok()?
    .ok()?;
    ServingStatus::try_from(r.into_inner().status).ok()
}

async fn wait_health(addr: &str, want: ServingStatus, within: Duration) -> Duration {
    let start = Instant::now();
    loop {
        if health(addr).await == Some(want) {
            return start.elapsed();
        }
        assert!(start.elapsed() < within, "health never said {want:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_damaged_database_is_refused_at_start_and_never_overwritten() {
    let scratch = Scratch::new("disks-damaged");
    let db = scratch.path("db.sqlite");
    sound_database(&scratch, &db, "a").await;
    let bytes = std::fs::read(&db).unwrap();
    for (name, damaged) in [
        ("truncated", bytes[..bytes.len() / 2 / 4096 * 4096].to_vec()),
        ("garbage", vec![0xA5u8; bytes.len()]),
    ] {
        let path = scratch.path(&format!("{name}.sqlite"));
        std::fs::write(&path, &damaged).unwrap();
        let stderr = refused_start(&path);
        assert!(stderr.contains("integrity_check"), "{name}: {stderr}");
        assert_eq!(
            std::fs::read(&path).unwrap(),
            damaged,
            "{name} left as it was"
        );
        assert!(
            !scratch.path(&format!("{name}.sqlite-wal")).exists(),
            "{name}: nothing written beside it"
        );
    }
    // The sound one still opens.
    let c = start_coordinator(&scratch, &db, &CoordinatorOptions::default(), "b").await;
    let mut cl = client(&c.addr, None).await;
    let runs = cl
        .list_runs(mfprc_proto::pb::ListRunsRequest {})
        .await
        .unwrap()
        .into_inner()
        .runs;
    assert_eq!(runs.len(), 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_read_only_filesystem_is_refused_naming_the_path() {
    let scratch = Scratch::new("disks-readonly");
    let Some(mount) = tmpfs_or_skip(&scratch.path("disk"), "8m") else {
        return;
    };
    let db = scratch.path("disk/db.sqlite");
    sound_database(&scratch, &db, "a").await;
    let bytes = std::fs::read(&db).unwrap();
    mount.remount("ro");
    let stderr = refused_start(&db);
    assert!(stderr.contains("read-only"), "{stderr}");
    assert_eq!(std::fs::read(&db).unwrap(), bytes);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_stops_the_coordinator_until_space_is_freed_and_loses_nothing() {
    let scratch = Scratch::new("disks-full");
    let Some(_mount) = tmpfs_or_skip(&scratch.path("disk"), "4m") else {
        return;
    };
    let db = scratch.path("disk/db.sqlite");
    // 8 x 40 evaluations of 40 ms on 4 slots.
    let spec = test_problem_spec("dtlz2", 8, 39, 9, 40);
    let expected = reference_digest(&spec);
    let mut c = start_coordinator(&scratch, &db, &CoordinatorOptions::default(), "a").await;
    let _w1 = start_worker(&scratch, &c.addr, None, 2, "w1");
    let _w2 = start_worker(&scratch, &c.addr, None, 2, "w2");
    let mut cl = client(&c.addr, None).await;
    let run_id = submit(&mut cl, &spec).await;
    // Let it store a generation or two, then fill the filesystem.
    let started = Instant::now();
    loop {
        let run = cl
            .get_run(mfprc_proto::pb::GetRunRequest { run_id })
            .await
            .unwrap()
            .into_inner();
        if run.evaluations >= 24 {
            break;
        }
        assert!(started.elapsed() < Duration::from_secs(60), "no progress");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let filler = scratch.path("disk/filler");
    {
        let mut f = std::fs::File::create(&filler).unwrap();
        let chunk = vec![0u8; 16 * 1024];
        while f.write_all(&chunk).is_ok() {}
        let _ = f.sync_all();
    }
    let stalled = wait_health(&c.addr, ServingStatus::NotServing, Duration::from_secs(60)).await;
    // A few retries later there is still one error about it in the log.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let log = std::fs::read_to_string(scratch.path("coordinator-a.log")).unwrap();
    assert_eq!(
        log.matches("cannot write the database").count(),
        1,
        "one clear error: {log}"
    );
    assert!(
        c.proc.child.try_wait().unwrap().is_none(),
        "the coordinator waits, it does not exit"
    );
    std::fs::remove_file(&filler).unwrap();
    let resumed = wait_health(&c.addr, ServingStatus::Serving, Duration::from_secs(60)).await;
    eprintln!(
        "NOT_SERVING {stalled:?} after the disk filled, SERVING {resumed:?} after space was freed"
    );
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.state, mfprc_runs::RunState::Finished);
    assert_eq!(end.population_digest, expected);
    let (_, evals) = results(&mut cl, run_id).await;
    assert_eq!(evals.len(), 8 * 40);
    let log = std::fs::read_to_string(scratch.path("coordinator-a.log")).unwrap();
    assert!(log.contains("the database accepts writes again"), "{log}");

    // After a hard restart on the same database nothing is lost.
    c.proc.kill();
    let c = start_coordinator(&scratch, &db, &CoordinatorOptions::default(), "b").await;
    let mut cl = client(&c.addr, None).await;
    let (_, again) = results(&mut cl, run_id).await;
    assert_eq!(again.len(), 8 * 40);
    let end = wait_finished(&c.addr, None, run_id).await;
    assert_eq!(end.population_digest, expected);
}
