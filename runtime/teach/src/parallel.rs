//! Jobs shared out to a few threads: each thread takes the next job until none is left or one
//! of them says stop (used by the experiment's trajectories and the demonstration survey).

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Runs `work` on every job on `threads` threads (at least one), in no set order. A job that
/// returns `Break` stops the others from taking new jobs.
pub(crate) fn work_queue<J: Sync>(
    jobs: &[J],
    threads: usize,
    work: impl Fn(&J) -> ControlFlow<()> + Sync,
) {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| {
                while !stop.load(Ordering::Relaxed) {
                    let Some(job) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) else {
                        return;
                    };
                    if work(job).is_break() {
                        stop.store(true, Ordering::Relaxed);
                    }
                }
            });
        }
    });
}
