//! A session that grows while a command runs: the command pushes frames, the server
//! hands the page what is new since it last asked.
//!
//! ```
//! use waldo_view::{Frame, Header, LiveSession};
//! let live = LiveSession::new(Header { title: "track".into(), ..Header::default() });
//! live.push(Frame::new(0.0));
//! live.push(Frame::new(0.01));
//! assert_eq!(live.len(), 2);
//! live.finish(); // the page stops polling
//! ```

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use serde::Serialize;

use crate::session::{Frame, Header, Session};

#[derive(Default)]
struct Inner {
    session: Session,
    done: bool,
    /// The whole document once the session is done (it no longer changes).
    cache: Option<Arc<Vec<u8>>>,
}

/// A shared, appendable session (cheap to clone; all clones are the same session).
#[derive(Clone, Default)]
pub struct LiveSession {
    inner: Arc<Mutex<Inner>>,
    reads: Arc<AtomicU64>,
}

/// What `/session.json?since=N` returns: the header, the frames from N on, and where
/// they stand.
#[derive(Serialize)]
struct Slice<'a> {
    #[serde(flatten)]
    header: &'a Header,
    /// Index of the first frame sent.
    first: usize,
    /// Number of frames the session has now.
    total: usize,
    /// No more frames will come.
    done: bool,
    frames: &'a [Frame],
}

impl LiveSession {
    /// A session that is still being made: frames come with [`push`](Self::push).
    pub fn new(header: Header) -> LiveSession {
        LiveSession {
            inner: Arc::new(Mutex::new(Inner {
                session: Session { header, frames: vec![] },
                done: false,
                cache: None,
            })),
            reads: Arc::default(),
        }
    }

    /// A finished session (a recorded folder).
    pub fn finished(session: Session) -> LiveSession {
        LiveSession { inner: Arc::new(Mutex::new(Inner { session, done: true, cache: None })), reads: Arc::default() }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic elsewhere while holding the lock leaves a whole session behind (every
        // mutation below is a single push or assignment), so it is safe to go on.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Append one frame.
    pub fn push(&self, frame: Frame) {
        let mut g = self.lock();
        g.session.frames.push(frame);
        g.cache = None;
    }

    /// Append frames.
    pub fn extend(&self, frames: impl IntoIterator<Item = Frame>) {
        let mut g = self.lock();
        g.session.frames.extend(frames);
        g.cache = None;
    }

    /// Change the header (e.g. the object once the scene is known).
    pub fn update_header(&self, f: impl FnOnce(&mut Header)) {
        let mut g = self.lock();
        f(&mut g.session.header);
        g.cache = None;
    }

    /// Mark the session finished: the page stops polling.
    pub fn finish(&self) {
        let mut g = self.lock();
        g.done = true;
        g.cache = None;
    }

    /// Number of frames so far.
    pub fn len(&self) -> usize {
        self.lock().session.frames.len()
    }

    /// Whether there are no frames yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether [`finish`](Self::finish) was called.
    pub fn is_done(&self) -> bool {
        self.lock().done
    }

    /// A copy of the whole session as it is now.
    pub fn snapshot(&self) -> Session {
        self.lock().session.clone()
    }

    /// How many times a watcher has fetched the session (through
    /// [`json_since`](Self::json_since)): a producer can wait for the page to be open
    /// before it starts.
    pub fn reads(&self) -> u64 {
        self.reads.load(Ordering::SeqCst)
    }

    /// The JSON document of the header and the frames from `since` on.
    pub fn json_since(&self, since: usize) -> Arc<Vec<u8>> {
        self.reads.fetch_add(1, Ordering::SeqCst);
        let mut g = self.lock();
        if since == 0 {
            if let Some(c) = &g.cache {
                return c.clone();
            }
        }
        let frames = &g.session.frames;
        let first = since.min(frames.len());
        let slice =
            Slice { header: &g.session.header, first, total: frames.len(), done: g.done, frames: &frames[first..] };
        let bytes = Arc::new(serde_json::to_vec(&slice).expect("a session serialises (its numbers are finite)"));
        if since == 0 && g.done {
            g.cache = Some(bytes.clone());
        }
        bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_carry_what_is_new() {
        let live = LiveSession::new(Header::default());
        live.extend((0..5).map(|k| Frame::new(k as f64)));
        let v: serde_json::Value = serde_json::from_slice(&live.json_since(3)).unwrap();
        assert_eq!(v["first"], 3);
        assert_eq!(v["total"], 5);
        assert_eq!(v["done"], false);
        assert_eq!(v["frames"].as_array().unwrap().len(), 2);
        assert_eq!(v["format"], "waldo-session/1");
        let v: serde_json::Value = serde_json::from_slice(&live.json_since(99)).unwrap();
        assert_eq!(v["first"], 5);
        live.finish();
        let a = live.json_since(0);
        assert!(Arc::ptr_eq(&a, &live.json_since(0)), "a finished session is serialised once");
        live.push(Frame::new(9.0));
        let v: serde_json::Value = serde_json::from_slice(&live.json_since(0)).unwrap();
        assert_eq!(v["total"], 6);
    }
}
