//! What every write shares: the interrupt that asks writes under way to stop and roll back (set
//! by the command line's Ctrl-C handler, a process-wide signal, which is why it is a static and
//! not a [`crate::engine::pipeline::BakeControl`]: the handler has no bake to reach), the count
//! of sets being written, and the errors a write reports.

use std::path::Path;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use crate::engine::error::{Error, Result};

/// A temporary untouched for this long belongs to a run that was interrupted.
pub(super) const STALE_AFTER: Duration = Duration::from_secs(10 * 60);

/// Sets of files being written now (an interrupt then waits for them to roll back).
static WRITING: AtomicUsize = AtomicUsize::new(0);
/// An interrupt asked the writes under way to stop.
static STOP: AtomicBool = AtomicBool::new(false);

/// Whether a set of files is being written (an interrupt should ask it to stop, not exit).
pub fn writing() -> bool {
    WRITING.load(Ordering::SeqCst) > 0
}

/// Asks the writes under way to stop and put their folder back as it was.
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Whether an interrupt asked the writes to stop.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// Counts a set of files as being written while it lives.
pub(super) struct Writing;

impl Writing {
    pub(super) fn start() -> Self {
        WRITING.fetch_add(1, Ordering::SeqCst);
        Self
    }
}

impl Drop for Writing {
    fn drop(&mut self) {
        WRITING.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A pause after each file, for the tests that interrupt a write (`ISODECAL_TEST_WRITE_DELAY_MS`,
/// read once per process: an export writes dozens of files).
pub(super) fn test_delay() {
    static DELAY: OnceLock<Option<Duration>> = OnceLock::new();
    let delay = DELAY.get_or_init(|| {
        std::env::var("ISODECAL_TEST_WRITE_DELAY_MS")
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
            .map(Duration::from_millis)
    });
    if let Some(d) = delay {
        std::thread::sleep(*d);
    }
}

pub(super) fn interrupted(dir: &Path) -> Result<()> {
    if stop_requested() {
        Err(write_error(dir, "interrupted; the folder is as it was"))
    } else {
        Ok(())
    }
}

pub(super) fn write_error(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Write {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}
