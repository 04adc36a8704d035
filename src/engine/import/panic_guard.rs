//! The last line against a panic in a third-party reader (the `gltf` crate asserts on some
//! malformed input that [`super::checks`] may not foresee): the panic becomes an error, and
//! its message is not printed over the one line the user gets.

use std::cell::Cell;
use std::panic::AssertUnwindSafe;
use std::sync::Once;

thread_local! {
    /// Whether this thread is inside [`guarded`] (its panics are reported, not printed).
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

static QUIET_HOOK: Once = Once::new();

/// Runs `work`; a panic in it comes back as `Err` with its message.
///
/// # Errors
/// The panic's message.
pub fn guarded<T>(work: impl FnOnce() -> T) -> Result<T, String> {
    QUIET_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(Cell::get) {
                previous(info);
            }
        }));
    });
    let was = GUARDED.with(|g| g.replace(true));
    let result = std::panic::catch_unwind(AssertUnwindSafe(work));
    GUARDED.with(|g| g.set(was));
    result.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown failure".into())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_its_message_and_work_runs_on() {
        let v: Vec<u32> = Vec::new();
        let index = v.len() + 3;
        let e = guarded(|| v[index]).expect_err("caught");
        assert!(e.contains("index out of bounds"), "{e}");
        assert_eq!(guarded(|| 7), Ok(7));
    }
}
