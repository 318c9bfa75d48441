//! Process-wide settings the binaries apply when they start.
//!
//! **A fixed mmap threshold.** glibc serves an allocation of at least `M_MMAP_THRESHOLD`
//! bytes (128 KiB at start) with its own mapping, returned to the system when freed, but by
//! default it raises the threshold to the size of each such block freed (up to 32 MiB). The
//! goal-value cache holds goals' layers of a megabyte or more and drops the least recently
//! used one as new goals come: after the first drop, later layers came from the heap, whose
//! freed holes are reused piecemeal and rarely returned, so a node's resident memory kept
//! drifting for an hour after its cache was full (`soak.sh 60`: 7.2 MB over the last 50
//! minutes, the cache's goal count flat). Setting the threshold once turns the adjustment
//! off: every block of 256 KiB or more is its own mapping, and a dropped goal's memory goes
//! back to the system as it is dropped. Smaller blocks (rows, messages, queues) are untouched.

/// The threshold: below the smallest goal layer of the bundled maps, above the buffers
/// a message or a plan allocates.
pub const MMAP_THRESHOLD_BYTES: i32 = 256 * 1024;

/// Fixes glibc's mmap threshold at [`MMAP_THRESHOLD_BYTES`] (a no-op off glibc). Returns
/// whether the allocator took the setting.
pub fn fix_mmap_threshold() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: `mallopt` only sets an allocator parameter; it is called at start, before
        // the binaries spawn any thread, and with a documented parameter and value.
        unsafe { libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES) == 1 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}
