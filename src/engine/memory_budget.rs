//! How much memory a bake may take: checked before the large allocations (decoded decal images,
//! textures, each decal's per-texel maps), so that a file that claims too much gets a message
//! naming it instead of an abort when memory runs out.

use super::error::{Error, Result};

/// Bytes a decal image takes per pixel once decoded: the 8-bit decode, then linear RGBA f32
/// with its mip pyramid (a third more).
pub const DECAL_BYTES_PER_PIXEL: u64 = 4 + 16 * 4 / 3;
/// Bytes a composited texture takes per texel (16-bit RGBA).
pub const TEXTURE_BYTES_PER_TEXEL: u64 = 8;
/// Bytes a decal's bake takes per texel of the texture it lands on: footprint lookup and
/// samples, map, coverage, weights, warp grid (measured on the wine glass at 4096²: about 60).
pub const BAKE_BYTES_PER_TEXEL: u64 = 64;
/// The share of the memory available at start a bake may take by default.
const DEFAULT_SHARE: f64 = 0.75;
/// The budget where the memory available cannot be read.
const FALLBACK: u64 = 8 << 30;

/// The share of the address-space limit (`ulimit -v`) a bake may take by default.
const AS_SHARE: f64 = 0.5;

/// The process's address-space limit in bytes (`RLIMIT_AS`), where it has one.
#[cfg(target_os = "linux")]
fn address_space_limit() -> Option<u64> {
    rustix::process::getrlimit(rustix::process::Resource::As).current
}

#[cfg(not(target_os = "linux"))]
fn address_space_limit() -> Option<u64> {
    None
}

/// A memory budget in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryBudget {
    /// The bytes a bake may take.
    pub bytes: u64,
}

impl MemoryBudget {
    /// A budget of `bytes`.
    pub fn new(bytes: u64) -> Self {
        Self { bytes }
    }

    /// Three quarters of the memory this machine had available when first asked (Linux's
    /// `MemAvailable`), or 8 GiB where that cannot be read; at most half the process's
    /// address-space limit. Read once a process: every bake
    /// (each drag step of the editor) asks, and what the process itself holds by then must not
    /// shrink its own budget.
    pub fn of_machine() -> Self {
        static AT_START: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
        Self::new(*AT_START.get_or_init(|| {
            let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
                let line = t.lines().find(|l| l.starts_with("MemAvailable:"))?;
                let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
                Some(kib * 1024)
            });
            let memory = available.map_or(FALLBACK, |a| (a as f64 * DEFAULT_SHARE) as u64);
            // Under `ulimit -v` an allocation past the limit aborts the process: the budget
            // stays well inside it (threads' stacks and the allocator's arenas take address
            // space that holds no data).
            address_space_limit().map_or(memory, |l| memory.min((l as f64 * AS_SHARE) as u64))
        }))
    }

    /// `Ok` when `need` bytes fit; else [`Error::OverBudget`] naming `what`.
    ///
    /// # Errors
    /// [`Error::OverBudget`].
    pub fn check(&self, what: impl FnOnce() -> String, need: u64) -> Result<()> {
        if need <= self.bytes {
            Ok(())
        } else {
            Err(Error::OverBudget {
                what: what(),
                need,
                budget: self.bytes,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_need_over_the_budget_is_named_with_both_sizes() {
        let b = MemoryBudget::new(1 << 30);
        assert!(b.check(|| "x".into(), 1 << 30).is_ok());
        let e = b
            .check(|| "decals[0].image".into(), 3 << 30)
            .expect_err("over");
        let text = e.to_string();
        assert!(
            text.contains("decals[0].image")
                && text.contains("3.00 GiB")
                && text.contains("1.00 GiB"),
            "{text}"
        );
        assert!(e.is_bad_input());
        assert!(MemoryBudget::of_machine().bytes > 0);
    }
}
