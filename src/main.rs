//! The `isodecal` binary: the command line over the library.

fn main() -> std::process::ExitCode {
    keep_freed_memory();
    isodecal::cli::main_with_args(std::env::args().collect())
}

/// A bake allocates and frees texture-sized buffers stage after stage. By default glibc maps
/// each large one fresh (and unmaps it on free), so every stage faults in zeroed pages again:
/// ~45% of a 4096² bake (wine glass 8×8: 2.9 s → 1.6 s with this). Large buffers come from the
/// heap instead and freed memory stays with the process for the next. One heap for every
/// thread: with one per worker (glibc's default), what one worker freed was not reused by
/// another and the process kept the sum of their peaks (car export 4096²: 1.85 GiB → 1.37–1.48
/// GiB, no slower: a bake allocates large buffers, seldom small ones on many threads).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[allow(unsafe_code)]
fn keep_freed_memory() {
    // SAFETY: mallopt only sets allocator parameters; called before any other thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, i32::MAX);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
        libc::mallopt(libc::M_TOP_PAD, 256 << 20);
        libc::mallopt(libc::M_ARENA_MAX, 1);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}
