//! The Server-Sent Events streams: a job's events read from the store (each
//! with its id, so `Last-Event-ID` replays from there; the stream ends after
//! the final state), and a vehicle's live events (with the kept ones after
//! `Last-Event-ID` first).

use std::collections::VecDeque;
use std::convert::Infallible;
use std::sync::Arc;
use std::time::Duration;

use axum::http::HeaderMap;
use axum::response::sse::Event;
use futures_util::stream::{self, Stream};
use tokio::sync::{broadcast, watch};

use super::store::{EventRow, JobState, Store};
use super::vehicles::VehicleEvent;

/// The `Last-Event-ID` of a request (a number), if any.
pub fn last_event_id(headers: &HeaderMap) -> Option<u64> {
    headers
        .get("last-event-id")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse().ok())
}

fn is_final_state(e: &EventRow) -> bool {
    e.kind == "state"
        && serde_json::from_str::<serde_json::Value>(&e.data)
            .ok()
            .and_then(|v| v["state"].as_str().and_then(JobState::parse))
            .is_some_and(JobState::is_final)
}

struct JobCursor {
    store: Arc<dyn Store>,
    changes: watch::Receiver<u64>,
    id: String,
    after: u64,
    pending: VecDeque<EventRow>,
    done: bool,
}

impl JobCursor {
    /// The next event, waiting for it; `None` once the final state was sent.
    async fn next(&mut self) -> Option<EventRow> {
        loop {
            if let Some(e) = self.pending.pop_front() {
                self.after = e.seq;
                if is_final_state(&e) {
                    self.done = true;
                }
                return Some(e);
            }
            if self.done {
                return None;
            }
            self.changes.borrow_and_update();
            let rows = self.store.events_after(&self.id, self.after).ok()?;
            if rows.is_empty() {
                // Nothing new: a job that is final (or gone) has nothing more.
                match self.store.job(&self.id).ok()? {
                    Some(j) if !j.state.is_final() => {}
                    _ => return None,
                }
                let _ = tokio::time::timeout(Duration::from_secs(1), self.changes.changed()).await;
            }
            self.pending.extend(rows);
        }
    }
}

/// Job `id`'s events after `after`, to the final state.
pub fn job_events(
    store: Arc<dyn Store>,
    changes: watch::Receiver<u64>,
    id: String,
    after: u64,
) -> impl Stream<Item = Result<Event, Infallible>> {
    let cursor = JobCursor {
        store,
        changes,
        id,
        after,
        pending: VecDeque::new(),
        done: false,
    };
    stream::unfold(cursor, |mut c| async move {
        let e = c.next().await?;
        let ev = Event::default()
            .id(e.seq.to_string())
            .event(e.kind.clone())
            .data(e.data);
        Some((Ok(ev), c))
    })
}

/// A vehicle's events: `past` first, then the live ones (a lagging reader
/// skips what it missed).
pub fn vehicle_events(
    rx: broadcast::Receiver<VehicleEvent>,
    past: Vec<VehicleEvent>,
) -> impl Stream<Item = Result<Event, Infallible>> {
    let state = (VecDeque::from(past), rx, 0u64);
    stream::unfold(state, |(mut past, mut rx, sent)| async move {
        let e = match past.pop_front() {
            Some(e) => e,
            None => loop {
                match rx.recv().await {
                    // Skips what the replay already sent.
                    Ok(e) if e.seq > sent => break e,
                    Ok(_) | Err(broadcast::error::RecvError::Lagged(_)) => continue,
                    Err(broadcast::error::RecvError::Closed) => return None,
                }
            },
        };
        let seq = e.seq;
        let ev = Event::default()
            .id(seq.to_string())
            .event(e.kind)
            .data(e.data);
        Some((Ok(ev), (past, rx, seq)))
    })
}
