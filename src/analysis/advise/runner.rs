//! Independent runs on a pool of threads: each mechanism is simulated on
//! its own, `jobs` at a time, and the results come back in input order.
//! The clock is the caller's (the library reads none).

use crate::analysis::failure::SetupError;
use crate::analysis::transient::{self, RunOptions, SimResult};
use crate::model::Mechanism;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// One finished run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The run, or why it could not start.
    pub result: Result<SimResult, SetupError>,
    /// Its wall time by the caller's clock \[s\].
    pub wall: f64,
}

/// Run every mechanism of `mechs` (no shapes recorded) on `jobs` threads
/// (at least 1, at most one per run); `clock` returns seconds.
pub fn run_all(mechs: &[Mechanism], jobs: usize, clock: &(dyn Fn() -> f64 + Sync)) -> Vec<Outcome> {
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Outcome>>> = mechs.iter().map(|_| Mutex::new(None)).collect();
    let work = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some(m) = mechs.get(i) else {
            break;
        };
        let t0 = clock();
        let result = transient::run(m, &RunOptions::default(), &mut ());
        let wall = clock() - t0;
        if let Ok(mut s) = slots[i].lock() {
            *s = Some(Outcome { result, wall });
        }
    };
    let threads = jobs.clamp(1, mechs.len().max(1));
    std::thread::scope(|s| {
        for _ in 1..threads {
            s.spawn(work);
        }
        work();
    });
    slots
        .into_iter()
        .map(|s| {
            s.into_inner().ok().flatten().unwrap_or_else(|| Outcome {
                result: Err(SetupError {
                    message: "the run's thread panicked".into(),
                    origins: Vec::new(),
                    hint: "report this as a bug".into(),
                }),
                wall: 0.0,
            })
        })
        .collect()
}
