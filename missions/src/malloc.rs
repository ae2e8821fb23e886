//! How the C allocator is set up for a process that allocates map-sized buffers.
//!
//! glibc's `malloc` raises its mmap threshold each time a large block is freed (up to 32 MB),
//! so after map analysis frees its grids, later blocks of a few MB come from per-thread heaps
//! that keep their pages when freed: on office_g (4.7 M cells) that held peak RSS near 150 MB
//! while the heap itself peaked near 65 MB. Fixing the threshold at glibc's own default
//! (128 KiB) returns every large block to the system when freed: 76 MB on the same run, for
//! about 5 % more CPU (docs/benchmarks.md, "building-scale").
//!
//! The threshold can only be set before `malloc` starts (its environment variable) or with
//! `mallopt`, which this workspace does not call (no `unsafe`). So the `roomtour` binary, on
//! glibc and when the variable is unset, executes itself once more with it set: the same
//! process id, arguments and environment otherwise. Other C libraries (musl, macOS) return
//! large blocks already and are left alone. Setting the variable yourself (to any value)
//! keeps your choice.

/// glibc's variable for the mmap threshold (bytes).
pub const MMAP_THRESHOLD_VAR: &str = "MALLOC_MMAP_THRESHOLD_";
/// The threshold set: glibc's default, kept fixed instead of rising.
pub const MMAP_THRESHOLD_BYTES: usize = 128 * 1024;

/// On glibc, when [`MMAP_THRESHOLD_VAR`] is unset: replaces this process with itself run with
/// it set. Returns (doing nothing) elsewhere, when it is set, or when the executable cannot be
/// run again (the process then goes on with glibc's default behaviour).
pub fn fix_mmap_threshold() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        use std::os::unix::process::CommandExt;
        if std::env::var_os(MMAP_THRESHOLD_VAR).is_some() {
            return;
        }
        let Ok(exe) = std::env::current_exe() else {
            return;
        };
        let mut args = std::env::args_os();
        let arg0 = args.next();
        let mut cmd = std::process::Command::new(exe);
        if let Some(arg0) = arg0 {
            cmd.arg0(arg0);
        }
        // `exec` only returns on failure; the process then runs as it is.
        let _failed = cmd
            .args(args)
            .env(MMAP_THRESHOLD_VAR, MMAP_THRESHOLD_BYTES.to_string())
            .exec();
    }
}
