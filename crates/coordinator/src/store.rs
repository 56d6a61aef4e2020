//! The embedded SQLite store: run specs, every evaluation, and engine checkpoints.
//!
//! Reals are stored losslessly: vectors of f64 (genes, objectives) as BLOBs of little-endian
//! bit patterns, scalars as REAL (IEEE doubles). The database runs in WAL mode with
//! `synchronous = NORMAL` by default (a committed transaction survives the process being
//! killed; `durability = "full"` also survives power loss).
//!
//! Storage stays bounded: only the last [`StoreOptions::checkpoints_kept`] engine
//! checkpoints of a run are kept, ended runs can be deleted, and new databases use
//! `auto_vacuum = INCREMENTAL` so that a deletion gives its pages back to the file system.
//! Start-up reads evaluations only of running runs and of ended studies (whose results are
//! their evaluations); an ended evolution is restored from its final checkpoint, and its
//! evaluations are read when asked for.
//!
//! Schema versions: 1 (the first), 2 adds `runs.request_id` (idempotent submits). A
//! version-1 database is migrated in place on open; a newer version is refused.

use std::path::Path;

use mfprc_nsga2::{CandidateId, Outcome};
use mfprc_runs::{CacheKey, EvaluationRecord, RunId, RunState};
use rusqlite::{Connection, OptionalExtension, params};
use thiserror::Error;

use mfprc_scheduler::{Action, StoredRun};

const SCHEMA_VERSION: i64 = 2;

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    run_id           INTEGER PRIMARY KEY,
    name             TEXT NOT NULL,
    spec_toml        TEXT NOT NULL,
    spec_json        TEXT NOT NULL,
    state            TEXT NOT NULL,
    created_unix_ms  INTEGER NOT NULL,
    finished_unix_ms INTEGER,
    error            TEXT,
    request_id       TEXT
);
CREATE TABLE IF NOT EXISTS evaluations (
    run_id           INTEGER NOT NULL REFERENCES runs(run_id),
    candidate_id     INTEGER NOT NULL,
    generation       INTEGER NOT NULL,
    genes            BLOB NOT NULL,
    objectives       BLOB,
    failure          TEXT,
    worker_id        TEXT NOT NULL,
    lease_id         INTEGER NOT NULL,
    duration_s       REAL NOT NULL,
    cached           INTEGER NOT NULL,
    diagnostics_json TEXT NOT NULL,
    cache_key        BLOB NOT NULL,
    PRIMARY KEY (run_id, candidate_id)
);
CREATE TABLE IF NOT EXISTS checkpoints (
    run_id     INTEGER NOT NULL REFERENCES runs(run_id),
    generation INTEGER NOT NULL,
    engine     BLOB NOT NULL,
    PRIMARY KEY (run_id, generation)
);
CREATE UNIQUE INDEX IF NOT EXISTS runs_request_id ON runs(request_id);
";

/// Storage settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StoreOptions {
    pub durability: Durability,
    /// Engine checkpoints kept per run (the newest; at least 1).
    pub checkpoints_kept: u32,
}

impl Default for StoreOptions {
    fn default() -> StoreOptions {
        StoreOptions {
            durability: Durability::Normal,
            checkpoints_kept: 2,
        }
    }
}

/// How hard a commit is made durable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Durability {
    /// Survives the process being killed (WAL, `synchronous = NORMAL`).
    #[default]
    Normal,
    /// Also survives power loss (`synchronous = FULL`).
    Full,
}

/// What to tell someone whose database has another schema version than this coordinator's.
fn schema_message(path: &str, found: i64, expected: i64) -> String {
    if found > expected {
        format!(
            "database {path} has schema version {found}, written by a newer mfprc; this coordinator reads schema versions 1 to {expected}: run the release that wrote it (a newer database is never downgraded), or name another --database"
        )
    } else {
        format!(
            "database {path} has schema version {found}, which no mfprc release wrote; this coordinator reads schema versions 1 to {expected}: it is left as it is; name another --database"
        )
    }
}

/// How often a commit that failed for want of space is tried again.
pub const DISK_RETRY: std::time::Duration = std::time::Duration::from_millis(500);

/// A failed database operation.
#[derive(Debug, Error)]
pub enum StoreError {
    #[error("database: {0}")]
    Sqlite(#[from] rusqlite::Error),
    #[error("{}", schema_message(path, *found, *expected))]
    Schema {
        path: String,
        found: i64,
        expected: i64,
    },
    #[error(
        "database {path} is read-only, and the coordinator writes every result there: make it writable, or name another --database"
    )]
    ReadOnly { path: String },
    #[error(
        "database {path} is damaged (SQLite's integrity_check: {verdict}); it is left as it is: restore it from a backup (`sqlite3 FILE .backup`), or name another --database to start afresh"
    )]
    Damaged { path: String, verdict: String },
    #[error("corrupt row in {table}: {reason}")]
    Corrupt { table: &'static str, reason: String },
    #[error("a commit failed: {0}")]
    CommitFailed(String),
}

impl StoreError {
    /// Whether the failure is a full disk (or quota), or a failed write: what freeing space
    /// can cure without anyone changing the data.
    pub fn is_out_of_space(&self) -> bool {
        matches!(
            self,
            StoreError::Sqlite(rusqlite::Error::SqliteFailure(f, _))
                if matches!(f.code, rusqlite::ErrorCode::DiskFull | rusqlite::ErrorCode::SystemIoFailure)
        )
    }
}

/// The store (one connection; the coordinator's driver thread owns it).
#[derive(Debug)]
pub struct Store {
    conn: Connection,
    options: StoreOptions,
    /// The database file (None: in memory).
    path: Option<std::path::PathBuf>,
}

/// A second, read-only connection for answers that read many rows (a run's evaluations)
/// without holding up the driver thread; WAL lets it read while the driver writes.
#[derive(Debug)]
pub struct StoreReader {
    conn: Connection,
}

/// Whether the database has the table `name`.
fn has_table(conn: &Connection, name: &str) -> Result<bool, StoreError> {
    Ok(conn.query_row(
        "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = ?1",
        [name],
        |r| r.get::<_, i64>(0),
    )? > 0)
}

/// Refuses a database whose schema version this coordinator cannot read, before anything
/// (a pragma included) is written to it.
fn check_version(conn: &Connection, path: &str) -> Result<(), StoreError> {
    if has_table(conn, "meta")? {
        let found: Option<String> = conn
            .query_row(
                "SELECT value FROM meta WHERE key = 'schema_version'",
                [],
                |r| r.get(0),
            )
            .optional()?;
        if let Some(found) = found.map(|v| v.parse::<i64>().unwrap_or(-1))
            && found != 1
            && found != SCHEMA_VERSION
        {
            return Err(StoreError::Schema {
                path: path.to_string(),
                found,
                expected: SCHEMA_VERSION,
            });
        }
    }
    Ok(())
}

/// Refuses an existing database this coordinator must not write to: read-only, not a
/// database, or damaged by `integrity_check`'s verdict (its first 8 findings).
fn check_existing(conn: &Connection, path: &str) -> Result<(), StoreError> {
    if conn.is_readonly(rusqlite::MAIN_DB)? {
        return Err(StoreError::ReadOnly {
            path: path.to_string(),
        });
    }
    let damaged = |verdict: String| StoreError::Damaged {
        path: path.to_string(),
        verdict,
    };
    let verdict: Vec<String> = {
        let mut stmt = match conn.prepare("PRAGMA integrity_check(8)") {
            Ok(s) => s,
            Err(e) => return Err(damaged(e.to_string())),
        };
        let rows = stmt
            .query_map([], |r| r.get::<_, String>(0))
            .and_then(|rows| rows.collect::<Result<Vec<_>, _>>());
        match rows {
            Ok(v) => v,
            Err(e) => return Err(damaged(e.to_string())),
        }
    };
    if verdict != ["ok"] {
        return Err(damaged(verdict.join("; ")));
    }
    Ok(())
}

fn f64s_to_blob(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_bits().to_le_bytes()).collect()
}

fn blob_to_f64s(b: &[u8]) -> Result<Vec<f64>, StoreError> {
    if !b.len().is_multiple_of(8) {
        return Err(StoreError::Corrupt {
            table: "evaluations",
            reason: format!("a vector blob of {} bytes", b.len()),
        });
    }
    Ok(b.chunks_exact(8)
        .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes"))))
        .collect())
}

impl Store {
    /// Opens (creating if needed) the database at `path`. An existing database is checked
    /// before anything is written to it: one that is read-only, or that SQLite's
    /// `integrity_check` finds damaged, is refused and left untouched.
    pub fn open(path: &Path, options: StoreOptions) -> Result<Store, StoreError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::create_dir_all(dir);
        }
        let shown = path.display().to_string();
        let existed = std::fs::metadata(path).is_ok_and(|m| m.len() > 0);
        let conn = Connection::open(path)?;
        if existed {
            check_existing(&conn, &shown)?;
            check_version(&conn, &shown)?;
        }
        let mut store = Store::init(conn, options, &shown)?;
        store.path = Some(path.to_path_buf());
        Ok(store)
    }

    /// A read-only connection to the same database (None for one in memory).
    pub fn reader(&self) -> Result<Option<StoreReader>, StoreError> {
        let Some(path) = &self.path else {
            return Ok(None);
        };
        let conn = Connection::open_with_flags(
            path,
            rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY | rusqlite::OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )?;
        conn.busy_timeout(std::time::Duration::from_secs(10))?;
        Ok(Some(StoreReader { conn }))
    }

    /// A database in memory (tests, benchmarks).
    pub fn open_in_memory() -> Result<Store, StoreError> {
        Store::init(
            Connection::open_in_memory()?,
            StoreOptions::default(),
            ":memory:",
        )
    }

    fn init(conn: Connection, options: StoreOptions, path: &str) -> Result<Store, StoreError> {
        conn.busy_timeout(std::time::Duration::from_secs(10))?;
        // Only takes effect on a new, empty database (before the first table).
        conn.pragma_update(None, "auto_vacuum", "INCREMENTAL")?;
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(
            None,
            "synchronous",
            match options.durability {
                Durability::Normal => "NORMAL",
                Durability::Full => "FULL",
            },
        )?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        if has_table(&conn, "runs")? {
            migrate_v1(&conn)?;
        }
        conn.execute_batch(SCHEMA)?;
        let found: Option<String> = conn
            .query_row(
                "SELECT value FROM meta WHERE key = 'schema_version'",
                [],
                |r| r.get(0),
            )
            .optional()?;
        match found {
            None => {
                conn.execute(
                    "INSERT INTO meta (key, value) VALUES ('schema_version', ?1)",
                    [SCHEMA_VERSION.to_string()],
                )?;
            }
            Some(v) if v.parse::<i64>() == Ok(1) => {
                conn.execute(
                    "UPDATE meta SET value = ?1 WHERE key = 'schema_version'",
                    [SCHEMA_VERSION.to_string()],
                )?;
                tracing::info!(database = path, "schema migrated from version 1 to 2");
            }
            // Any version but 1 and this one was refused by `check_version`, before anything
            // was written.
            Some(_) => {}
        }
        Ok(Store {
            conn,
            options,
            path: None,
        })
    }

    /// [`Store::apply`], waiting out a full disk: while the commit fails for want of space
    /// (or a failed write), it logs one clear error, retries every `DISK_RETRY`, and carries
    /// on when a write succeeds. Nothing is acknowledged meanwhile, so nothing is leased
    /// (health reads NOT_SERVING: the driver does not answer). `stop` ends the wait with
    /// the error (the batch unacknowledged; a restart resumes from what was committed).
    pub fn apply_waiting_for_space(
        &mut self,
        actions: &[Action],
        stop: &std::sync::atomic::AtomicBool,
    ) -> Result<(), StoreError> {
        let mut since: Option<std::time::Instant> = None;
        loop {
            match self.apply(actions) {
                Ok(()) => {
                    if let Some(t) = since {
                        tracing::warn!(
                            database = %self.shown(),
                            waited_s = t.elapsed().as_secs_f64(),
                            "the database accepts writes again: carrying on"
                        );
                    }
                    return Ok(());
                }
                Err(e) if e.is_out_of_space() => {
                    if since.is_none() {
                        tracing::error!(
                            database = %self.shown(),
                            error = %e,
                            "cannot write the database (its disk is full?): nothing is acknowledged or leased until a write succeeds; free space and the coordinator carries on by itself"
                        );
                        since = Some(std::time::Instant::now());
                    }
                    if stop.load(std::sync::atomic::Ordering::Relaxed) {
                        return Err(e);
                    }
                    std::thread::sleep(DISK_RETRY);
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The database's path for logs (`:memory:` for one in memory).
    fn shown(&self) -> String {
        self.path
            .as_ref()
            .map_or_else(|| ":memory:".to_string(), |p| p.display().to_string())
    }

    /// Carries out the persisting actions in one transaction (events are skipped).
    pub fn apply(&mut self, actions: &[Action]) -> Result<(), StoreError> {
        if !actions.iter().any(|a| !matches!(a, Action::Event { .. })) {
            return Ok(());
        }
        let mut deleted = false;
        let tx = self.conn.transaction()?;
        for action in actions {
            match action {
                Action::InsertRun {
                    run_id,
                    name,
                    spec_toml,
                    spec_json,
                    created_unix_ms,
                    request_id,
                } => {
                    tx.prepare_cached(
                        "INSERT INTO runs (run_id, name, spec_toml, spec_json, state, created_unix_ms, request_id)
                         VALUES (?1, ?2, ?3, ?4, 'running', ?5, ?6)",
                    )?
                    .execute(params![*run_id as i64, name, spec_toml, spec_json, created_unix_ms, request_id])?;
                }
                Action::DeleteRun { run_id } => {
                    for table in ["evaluations", "checkpoints", "runs"] {
                        tx.execute(
                            &format!("DELETE FROM {table} WHERE run_id = ?1"),
                            [*run_id as i64],
                        )?;
                    }
                    deleted = true;
                }
                Action::UpdateRun {
                    run_id,
                    state,
                    finished_unix_ms,
                    error,
                } => {
                    tx.prepare_cached(
                        "UPDATE runs SET state = ?2, finished_unix_ms = ?3, error = ?4 WHERE run_id = ?1",
                    )?
                    .execute(params![*run_id as i64, state.as_str(), finished_unix_ms, error])?;
                }
                Action::StoreEvaluation(e) => {
                    tx.prepare_cached(
                        "INSERT OR IGNORE INTO evaluations (run_id, candidate_id, generation, genes,
                             objectives, failure, worker_id, lease_id, duration_s, cached,
                             diagnostics_json, cache_key)
                         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
                    )?
                    .execute(params![
                        e.run_id as i64,
                        e.candidate_id.0 as i64,
                        e.generation,
                        f64s_to_blob(&e.genes),
                        e.outcome.objectives().map(f64s_to_blob),
                        e.failure,
                        e.worker_id,
                        e.lease_id as i64,
                        e.duration_s,
                        e.cached,
                        e.diagnostics_json,
                        &e.cache_key.0[..],
                    ])?;
                }
                Action::DiscardEvaluation {
                    run_id,
                    candidate_id,
                } => {
                    tx.prepare_cached(
                        "DELETE FROM evaluations WHERE run_id = ?1 AND candidate_id = ?2",
                    )?
                    .execute(params![*run_id as i64, candidate_id.0 as i64])?;
                }
                Action::StoreCheckpoint {
                    run_id,
                    generation,
                    engine,
                } => {
                    tx.prepare_cached(
                        "INSERT OR REPLACE INTO checkpoints (run_id, generation, engine) VALUES (?1, ?2, ?3)",
                    )?
                    .execute(params![*run_id as i64, generation, engine])?;
                    let keep = self.options.checkpoints_kept.max(1);
                    tx.prepare_cached(
                        "DELETE FROM checkpoints WHERE run_id = ?1 AND generation + ?2 <= ?3",
                    )?
                    .execute(params![*run_id as i64, keep, generation])?;
                }
                Action::Event { .. } => {}
            }
        }
        tx.commit()?;
        if deleted {
            // Hands freed pages back to the file system (a no-op without auto_vacuum).
            self.conn.execute_batch("PRAGMA incremental_vacuum;")?;
        }
        Ok(())
    }

    /// Every stored run with its latest checkpoint and evaluations, in run-id order.
    pub fn load_runs(&self) -> Result<Vec<StoredRun>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT run_id, spec_json, spec_toml, state, created_unix_ms, finished_unix_ms, error,
                    request_id, (SELECT COUNT(*) FROM evaluations e WHERE e.run_id = runs.run_id AND e.cached)
             FROM runs ORDER BY run_id",
        )?;
        let rows = stmt.query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, String>(2)?,
                r.get::<_, String>(3)?,
                r.get::<_, i64>(4)?,
                r.get::<_, Option<i64>>(5)?,
                r.get::<_, Option<String>>(6)?,
                r.get::<_, Option<String>>(7)?,
                r.get::<_, i64>(8)?,
            ))
        })?;
        let mut out = Vec::new();
        for row in rows {
            let (run_id, spec_json, spec_toml, state, created, finished, error, request_id, hits) =
                row?;
            let run_id = run_id as RunId;
            let state = RunState::parse(&state).ok_or_else(|| StoreError::Corrupt {
                table: "runs",
                reason: format!("run {run_id} has state {state:?}"),
            })?;
            let checkpoint: Option<Vec<u8>> = self
                .conn
                .query_row(
                    "SELECT engine FROM checkpoints WHERE run_id = ?1 ORDER BY generation DESC LIMIT 1",
                    [run_id as i64],
                    |r| r.get(0),
                )
                .optional()?;
            // An ended evolution is whole in its final checkpoint: its evaluations are
            // read only when a client asks for them.
            let lazy = state.is_terminal() && checkpoint.is_some();
            let evaluations = if lazy {
                Vec::new()
            } else {
                self.evaluations(run_id)?
            };
            out.push(StoredRun {
                run_id,
                spec_json,
                spec_toml,
                state,
                created_unix_ms: created,
                finished_unix_ms: finished,
                error,
                request_id,
                cache_hits: hits as u64,
                checkpoint,
                evaluations,
            });
        }
        Ok(out)
    }

    /// Every stored evaluation of a run, in candidate order.
    pub fn evaluations(&self, run_id: RunId) -> Result<Vec<EvaluationRecord>, StoreError> {
        evaluations(&self.conn, run_id)
    }

    /// The newest `limit` valid evaluations, newest first (to warm the result cache).
    pub fn recent_evaluations(&self, limit: usize) -> Result<Vec<EvaluationRecord>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT run_id, candidate_id FROM evaluations WHERE objectives IS NOT NULL
             ORDER BY rowid DESC LIMIT ?1",
        )?;
        let keys: Vec<(i64, i64)> = stmt
            .query_map([limit as i64], |r| Ok((r.get(0)?, r.get(1)?)))?
            .collect::<Result<_, _>>()?;
        let mut out = Vec::with_capacity(keys.len());
        for (run_id, candidate) in keys {
            out.extend(evaluation_rows(
                &self.conn,
                "WHERE run_id = ?1 AND candidate_id = ?2",
                params![run_id, candidate],
                run_id as RunId,
            )?);
        }
        Ok(out)
    }

    /// Number of checkpoints stored for a run.
    pub fn checkpoint_count(&self, run_id: RunId) -> Result<u64, StoreError> {
        Ok(self.conn.query_row(
            "SELECT COUNT(*) FROM checkpoints WHERE run_id = ?1",
            [run_id as i64],
            |r| r.get::<_, i64>(0),
        )? as u64)
    }
}

impl StoreReader {
    /// Every stored evaluation of a run, in candidate order.
    pub fn evaluations(&self, run_id: RunId) -> Result<Vec<EvaluationRecord>, StoreError> {
        evaluations(&self.conn, run_id)
    }
}

/// Adds `runs.request_id` to a version-1 database (idempotent).
fn migrate_v1(conn: &Connection) -> Result<(), StoreError> {
    let has: bool = conn
        .prepare("SELECT 1 FROM pragma_table_info('runs') WHERE name = 'request_id'")?
        .exists([])?;
    if !has {
        conn.execute_batch("ALTER TABLE runs ADD COLUMN request_id TEXT;")?;
    }
    Ok(())
}

fn evaluations(conn: &Connection, run_id: RunId) -> Result<Vec<EvaluationRecord>, StoreError> {
    evaluation_rows(conn, "WHERE run_id = ?1", params![run_id as i64], run_id)
}

fn evaluation_rows(
    conn: &Connection,
    filter: &str,
    args: &[&dyn rusqlite::ToSql],
    run_id: RunId,
) -> Result<Vec<EvaluationRecord>, StoreError> {
    let mut stmt = conn.prepare_cached(&format!(
        "SELECT candidate_id, generation, genes, objectives, failure, worker_id, lease_id,
                    duration_s, cached, diagnostics_json, cache_key
             FROM evaluations {filter} ORDER BY candidate_id"
    ))?;
    let rows = stmt.query_map(args, |r| {
        Ok((
            r.get::<_, i64>(0)?,
            r.get::<_, u32>(1)?,
            r.get::<_, Vec<u8>>(2)?,
            r.get::<_, Option<Vec<u8>>>(3)?,
            r.get::<_, Option<String>>(4)?,
            r.get::<_, String>(5)?,
            r.get::<_, i64>(6)?,
            r.get::<_, f64>(7)?,
            r.get::<_, bool>(8)?,
            r.get::<_, String>(9)?,
            r.get::<_, Vec<u8>>(10)?,
        ))
    })?;
    let mut out = Vec::new();
    for row in rows {
        let (
            cand,
            generation,
            genes,
            objectives,
            failure,
            worker_id,
            lease,
            dur,
            cached,
            diag,
            key,
        ) = row?;
        let cache_key: [u8; 32] = key.as_slice().try_into().map_err(|_| StoreError::Corrupt {
            table: "evaluations",
            reason: format!("cache key of {} bytes", key.len()),
        })?;
        out.push(EvaluationRecord {
            run_id,
            candidate_id: CandidateId(cand as u64),
            generation,
            genes: blob_to_f64s(&genes)?,
            outcome: match objectives {
                Some(b) => Outcome::Objectives(blob_to_f64s(&b)?),
                None => Outcome::Failed,
            },
            failure,
            worker_id,
            lease_id: lease as u64,
            duration_s: dur,
            cached,
            diagnostics_json: diag,
            cache_key: CacheKey(cache_key),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluations_round_trip_bit_for_bit() {
        let mut store = Store::open_in_memory().unwrap();
        let record = EvaluationRecord {
            run_id: 1,
            candidate_id: CandidateId(7),
            generation: 0,
            genes: vec![0.1, -0.0, 1e-310, f64::MAX],
            outcome: Outcome::Objectives(vec![f64::MIN_POSITIVE, 2.5, -20.0]),
            failure: Some("diverged".into()),
            worker_id: "w1".into(),
            lease_id: u64::MAX - 3,
            duration_s: 0.125,
            cached: false,
            diagnostics_json: "{}".into(),
            cache_key: CacheKey([9; 32]),
        };
        store
            .apply(&[
                Action::InsertRun {
                    run_id: 1,
                    name: "t".into(),
                    spec_toml: String::new(),
                    spec_json: "{}".into(),
                    created_unix_ms: 5,
                    request_id: None,
                },
                Action::StoreEvaluation(Box::new(record.clone())),
                Action::StoreCheckpoint {
                    run_id: 1,
                    generation: 0,
                    engine: vec![1, 2, 3],
                },
                Action::StoreCheckpoint {
                    run_id: 1,
                    generation: 1,
                    engine: vec![4],
                },
            ])
            .unwrap();
        let runs = store.load_runs().unwrap();
        assert_eq!(runs.len(), 1);
        assert_eq!(runs[0].checkpoint.as_deref(), Some(&[4u8][..]));
        let back = &runs[0].evaluations[0];
        assert_eq!(back, &record);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.genes), bits(&record.genes));
    }
}
