//! A concurrent runner for independent cases: `jobs` worker threads take
//! the next case from a shared counter, so a slow case never holds up the
//! others; results come back in input order.
//!
//! Plain `std::thread::scope` rather than a thread pool crate: each case is
//! a whole simulation (milliseconds to minutes), so scheduling costs
//! nothing next to it, and the workers borrow the caller's data without
//! `'static` bounds. A panicking case is caught and reported as `None`;
//! it never stops the others.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

/// Run `work` on every item with up to `jobs` threads (at least 1). After
/// each case, on the calling thread, `done(index, &result)` is called
/// (for progress; in completion order). Returns the results in item
/// order; `None` where `work` panicked.
pub fn run_concurrently<T, R, W, D>(
    items: &[T],
    jobs: usize,
    work: W,
    mut done: D,
) -> Vec<Option<R>>
where
    T: Sync,
    R: Send,
    W: Fn(&T) -> R + Sync,
    D: FnMut(usize, Option<&R>),
{
    let mut out: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    if items.is_empty() {
        return out;
    }
    let jobs = jobs.clamp(1, items.len());
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(usize, Option<R>)>();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, work) = (&next, &work);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(item))).ok();
                if tx.send((i, r)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (i, r) in rx {
            done(i, r.as_ref());
            out[i] = r;
        }
    });
    out
}
