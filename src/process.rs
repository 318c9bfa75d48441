//! Process-wide memory housekeeping for the binaries.
//!
//! **Free memory handed back after the cache drops goals.** The goal-value cache holds goals'
//! layers of a megabyte or more and, once full, drops the least recently used goal as each new
//! one comes. glibc keeps what a program frees for its next allocations: blocks of
//! `M_MMAP_THRESHOLD` or more are their own mappings at first, but each such block freed
//! raises the threshold to its size, so later layers come from the heaps of the threads that
//! allocate them (the executor's, the completions'), where freed holes are reused piecemeal
//! and rarely returned. A node whose cache was full kept growing for the rest of an hour
//! (`soak.sh 60`: 7.2 MB over the last 50 minutes, the cache's goal count flat). After a
//! drop the node asks the allocator to return every whole free page (`malloc_trim`, which
//! also walks the other threads' heaps), off its executor.
//!
//! Fixing the threshold instead (every block of 256 KiB its own mapping) was tried. It held
//! the soak flat (0.9 MB over the last 50 minutes, by the least-squares line), but slowed the
//! short cold plans: on the Nav2 depot's costmap, 40 queries, the p95 over a tuned A* was
//! 9.8-11.0x in three runs against 5.4-5.5x without it (and 21.8x once, one query), the
//! slowest short plans (A* 0.02-0.04 ms) taking 1.7-2x as long and one 7x, with barely more
//! system calls (27 mmap and 15 munmap for three queries, against 21 and 6); a goal's
//! completion took 15% longer.

/// Returns the allocator's whole free pages to the system (glibc's `malloc_trim(0)`; a no-op
/// elsewhere). Returns whether any memory was released.
pub fn release_free_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: `malloc_trim` only returns free memory to the system; glibc documents it as
        // safe to call from any thread at any time (it takes each arena's lock).
        unsafe { libc::malloc_trim(0) == 1 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}
