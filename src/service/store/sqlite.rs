//! [`Store`] on SQLite (rusqlite with its bundled SQLite): one file
//! `DIR/service.sqlite` in WAL mode, so jobs, events and results survive a
//! restart and a `kill -9` (every change is one committed transaction).

use std::path::Path;
use std::sync::Mutex;

use rusqlite::{params, Connection, OptionalExtension};

use super::{ActionRow, EventRow, JobRow, JobState, NewJob, Store, StoreError, StoreResult};

/// The SQLite store: one connection for the writes and one for the reads
/// (WAL lets a read go on while a write commits), each behind a mutex;
/// every call is a few short statements.
pub struct SqliteStore {
    conn: Mutex<Connection>,
    reader: Mutex<Connection>,
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY,
    scenario_name TEXT NOT NULL,
    scheme TEXT NOT NULL,
    scenario_toml TEXT NOT NULL,
    created TEXT NOT NULL,
    idempotency_key TEXT UNIQUE,
    state TEXT NOT NULL,
    progress_json TEXT NOT NULL,
    error TEXT,
    average_power_w REAL,
    plan_json TEXT
);
CREATE TABLE IF NOT EXISTS events (
    job_id TEXT NOT NULL,
    seq INTEGER NOT NULL,
    kind TEXT NOT NULL,
    data TEXT NOT NULL,
    PRIMARY KEY (job_id, seq)
);
CREATE TABLE IF NOT EXISTS actions (
    id TEXT PRIMARY KEY,
    vehicle TEXT NOT NULL,
    kind TEXT NOT NULL,
    plan TEXT,
    content_hash TEXT,
    created TEXT NOT NULL,
    state TEXT NOT NULL,
    progress REAL NOT NULL,
    error TEXT
);
";

/// The progress object of a job that has not reported yet.
pub const EMPTY_PROGRESS: &str =
    r#"{"phase":null,"round":null,"objective_w":null,"gap_to_bound":null}"#;

impl SqliteStore {
    /// Opens (or creates) `path` in WAL mode with the schema.
    pub fn open(path: &Path) -> StoreResult<SqliteStore> {
        let conn = Connection::open(path)?;
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        conn.execute_batch(SCHEMA)?;
        let reader = Connection::open(path)?;
        reader.busy_timeout(std::time::Duration::from_secs(5))?;
        Ok(SqliteStore {
            conn: Mutex::new(conn),
            reader: Mutex::new(reader),
        })
    }

    fn with<T>(&self, f: impl FnOnce(&mut Connection) -> rusqlite::Result<T>) -> StoreResult<T> {
        let mut c = self
            .conn
            .lock()
            .map_err(|_| StoreError("the store's lock is poisoned".into()))?;
        Ok(f(&mut c)?)
    }

    fn read<T>(&self, f: impl FnOnce(&mut Connection) -> rusqlite::Result<T>) -> StoreResult<T> {
        let mut c = self
            .reader
            .lock()
            .map_err(|_| StoreError("the store's lock is poisoned".into()))?;
        Ok(f(&mut c)?)
    }
}

fn append(
    tx: &rusqlite::Transaction<'_>,
    id: &str,
    kind: &str,
    data: &str,
) -> rusqlite::Result<u64> {
    let seq: i64 = tx.query_row(
        "SELECT COALESCE(MAX(seq), 0) + 1 FROM events WHERE job_id = ?1",
        [id],
        |r| r.get(0),
    )?;
    tx.execute(
        "INSERT INTO events (job_id, seq, kind, data) VALUES (?1, ?2, ?3, ?4)",
        params![id, seq, kind, data],
    )?;
    Ok(seq as u64)
}

fn state_event(state: JobState, error: Option<&str>) -> String {
    let mut v = serde_json::json!({ "state": state.as_str() });
    if let Some(e) = error {
        v["error"] = e.into();
    }
    v.to_string()
}

const JOB_COLUMNS: &str = "id, scenario_name, scheme, scenario_toml, created, idempotency_key, \
                           state, progress_json, error, average_power_w";

fn job_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<JobRow> {
    let state: String = r.get(6)?;
    Ok(JobRow {
        job: NewJob {
            id: r.get(0)?,
            scenario_name: r.get(1)?,
            scheme: r.get(2)?,
            scenario_toml: r.get(3)?,
            created: r.get(4)?,
            idempotency_key: r.get(5)?,
        },
        state: JobState::parse(&state).unwrap_or(JobState::Failed),
        progress_json: r.get(7)?,
        error: r.get(8)?,
        average_power_w: r.get(9)?,
    })
}

impl Store for SqliteStore {
    fn insert_job(&self, j: &NewJob) -> StoreResult<()> {
        self.with(|c| {
            c.execute(
                "INSERT INTO jobs (id, scenario_name, scheme, scenario_toml, created, \
                 idempotency_key, state, progress_json) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                params![
                    j.id,
                    j.scenario_name,
                    j.scheme,
                    j.scenario_toml,
                    j.created,
                    j.idempotency_key,
                    JobState::Queued.as_str(),
                    EMPTY_PROGRESS
                ],
            )
            .map(|_| ())
        })
    }

    fn job(&self, id: &str) -> StoreResult<Option<JobRow>> {
        self.read(|c| {
            c.query_row(
                &format!("SELECT {JOB_COLUMNS} FROM jobs WHERE id = ?1"),
                [id],
                job_row,
            )
            .optional()
        })
    }

    fn job_by_key(&self, key: &str) -> StoreResult<Option<String>> {
        self.read(|c| {
            c.query_row(
                "SELECT id FROM jobs WHERE idempotency_key = ?1",
                [key],
                |r| r.get(0),
            )
            .optional()
        })
    }

    fn jobs(&self) -> StoreResult<Vec<JobRow>> {
        self.read(|c| {
            let mut st = c.prepare(&format!(
                "SELECT {JOB_COLUMNS} FROM jobs ORDER BY created, rowid"
            ))?;
            let rows = st.query_map([], job_row)?;
            rows.collect()
        })
    }

    fn transition(&self, id: &str, to: JobState, error: Option<&str>) -> StoreResult<Option<u64>> {
        self.with(|c| {
            let tx = c.transaction()?;
            let n = tx.execute(
                "UPDATE jobs SET state = ?2, error = ?3 WHERE id = ?1 \
                 AND state IN ('queued', 'running')",
                params![id, to.as_str(), error],
            )?;
            if n == 0 {
                return Ok(None);
            }
            let seq = append(&tx, id, "state", &state_event(to, error))?;
            tx.commit()?;
            Ok(Some(seq))
        })
    }

    fn succeed(&self, id: &str, plan_json: &str, average_power_w: f64) -> StoreResult<Option<u64>> {
        self.with(|c| {
            let tx = c.transaction()?;
            let n = tx.execute(
                "UPDATE jobs SET state = 'succeeded', plan_json = ?2, average_power_w = ?3 \
                 WHERE id = ?1 AND state = 'running'",
                params![id, plan_json, average_power_w],
            )?;
            if n == 0 {
                return Ok(None);
            }
            let seq = append(&tx, id, "state", &state_event(JobState::Succeeded, None))?;
            tx.commit()?;
            Ok(Some(seq))
        })
    }

    fn progress(&self, id: &str, progress_json: &str) -> StoreResult<u64> {
        self.with(|c| {
            let tx = c.transaction()?;
            tx.execute(
                "UPDATE jobs SET progress_json = ?2 WHERE id = ?1",
                params![id, progress_json],
            )?;
            let seq = append(&tx, id, "progress", progress_json)?;
            tx.commit()?;
            Ok(seq)
        })
    }

    fn events_after(&self, id: &str, after: u64) -> StoreResult<Vec<EventRow>> {
        self.read(|c| {
            let mut st = c.prepare(
                "SELECT seq, kind, data FROM events WHERE job_id = ?1 AND seq > ?2 ORDER BY seq",
            )?;
            let rows = st.query_map(params![id, after as i64], |r| {
                Ok(EventRow {
                    seq: r.get::<_, i64>(0)? as u64,
                    kind: r.get(1)?,
                    data: r.get(2)?,
                })
            })?;
            rows.collect()
        })
    }

    fn plan_json(&self, id: &str) -> StoreResult<Option<String>> {
        self.read(|c| {
            c.query_row("SELECT plan_json FROM jobs WHERE id = ?1", [id], |r| {
                r.get::<_, Option<String>>(0)
            })
            .optional()
            .map(Option::flatten)
        })
    }

    fn delete_job(&self, id: &str) -> StoreResult<bool> {
        self.with(|c| {
            let tx = c.transaction()?;
            tx.execute("DELETE FROM events WHERE job_id = ?1", [id])?;
            let n = tx.execute("DELETE FROM jobs WHERE id = ?1", [id])?;
            tx.commit()?;
            Ok(n > 0)
        })
    }

    fn interrupt_running(&self) -> StoreResult<Vec<String>> {
        let ids: Vec<String> = self.with(|c| {
            let mut st = c.prepare("SELECT id FROM jobs WHERE state = 'running'")?;
            let rows = st.query_map([], |r| r.get(0))?;
            rows.collect()
        })?;
        for id in &ids {
            self.transition(
                id,
                JobState::Interrupted,
                Some("the service stopped while this job was running"),
            )?;
        }
        Ok(ids)
    }

    fn queued(&self) -> StoreResult<Vec<String>> {
        self.read(|c| {
            let mut st =
                c.prepare("SELECT id FROM jobs WHERE state = 'queued' ORDER BY created, rowid")?;
            let rows = st.query_map([], |r| r.get(0))?;
            rows.collect()
        })
    }

    fn put_action(&self, a: &ActionRow) -> StoreResult<()> {
        self.with(|c| {
            c.execute(
                "INSERT OR REPLACE INTO actions (id, vehicle, kind, plan, content_hash, created, \
                 state, progress, error) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
                params![
                    a.id,
                    a.vehicle,
                    a.kind,
                    a.plan,
                    a.content_hash,
                    a.created,
                    a.state,
                    a.progress,
                    a.error
                ],
            )
            .map(|_| ())
        })
    }

    fn action(&self, vehicle: &str, id: &str) -> StoreResult<Option<ActionRow>> {
        self.read(|c| {
            c.query_row(
                "SELECT id, vehicle, kind, plan, content_hash, created, state, progress, error \
                 FROM actions WHERE id = ?1 AND vehicle = ?2",
                [id, vehicle],
                |r| {
                    Ok(ActionRow {
                        id: r.get(0)?,
                        vehicle: r.get(1)?,
                        kind: r.get(2)?,
                        plan: r.get(3)?,
                        content_hash: r.get(4)?,
                        created: r.get(5)?,
                        state: r.get(6)?,
                        progress: r.get(7)?,
                        error: r.get(8)?,
                    })
                },
            )
            .optional()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(id: &str, key: Option<&str>) -> NewJob {
        NewJob {
            id: id.into(),
            scenario_name: "paper-fig3".into(),
            scheme: "proposed".into(),
            scenario_toml: "x = 1".into(),
            created: "2026-12-17T16:00:00Z".into(),
            idempotency_key: key.map(str::to_string),
        }
    }

    #[test]
    fn a_job_goes_through_its_states_with_numbered_events() {
        let dir = tempfile::tempdir().unwrap();
        let s = SqliteStore::open(&dir.path().join("s.sqlite")).unwrap();
        s.insert_job(&job("a", Some("k1"))).unwrap();
        assert_eq!(s.job_by_key("k1").unwrap().as_deref(), Some("a"));
        assert_eq!(s.transition("a", JobState::Running, None).unwrap(), Some(1));
        assert_eq!(s.progress("a", r#"{"round":1}"#).unwrap(), 2);
        assert_eq!(s.succeed("a", "{}", 129.85).unwrap(), Some(3));
        // Final: no further transition, no second success.
        assert_eq!(s.transition("a", JobState::Cancelled, None).unwrap(), None);
        assert_eq!(s.succeed("a", "{}", 1.0).unwrap(), None);
        let row = s.job("a").unwrap().unwrap();
        assert_eq!(row.state, JobState::Succeeded);
        assert_eq!(row.average_power_w, Some(129.85));
        let after1: Vec<u64> = s
            .events_after("a", 1)
            .unwrap()
            .iter()
            .map(|e| e.seq)
            .collect();
        assert_eq!(after1, [2, 3]);
        assert_eq!(s.plan_json("a").unwrap().as_deref(), Some("{}"));
        assert!(s.delete_job("a").unwrap());
        assert!(s.job("a").unwrap().is_none());
        assert!(s.events_after("a", 0).unwrap().is_empty());
    }

    #[test]
    fn running_jobs_are_interrupted_when_reopened() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.sqlite");
        {
            let s = SqliteStore::open(&path).unwrap();
            s.insert_job(&job("r", None)).unwrap();
            s.insert_job(&job("q", None)).unwrap();
            s.transition("r", JobState::Running, None).unwrap();
        }
        let s = SqliteStore::open(&path).unwrap();
        assert_eq!(s.interrupt_running().unwrap(), ["r"]);
        assert_eq!(s.job("r").unwrap().unwrap().state, JobState::Interrupted);
        assert_eq!(s.queued().unwrap(), ["q"]);
    }
}
