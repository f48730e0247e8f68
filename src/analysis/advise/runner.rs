//! Independent runs on a pool of threads: each job is simulated on its own,
//! `threads` at a time, taken in the order given (the caller puts the
//! longest first), and the results come back in input order. The clock is
//! the caller's (the library reads none).
//!
//! A job may stop early ([`Stop`]): once its change ([`super::change`])
//! against a finished reference run exceeds a bound, the run is stopped
//! there. Its rows are then exactly the first rows of the full run (the
//! same steps, stopped after one), so the change of the stopped run is a
//! lower bound of the full run's: the maximum over fewer times, divided by
//! the same peaks of the reference.

use super::compare::divisors;
use crate::analysis::failure::SetupError;
use crate::analysis::study::interpolate;
use crate::analysis::transient::{self, Observer, RunOptions, SimResult};
use crate::model::Mechanism;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// One finished run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The run, or why it could not start.
    pub result: Result<SimResult, SetupError>,
    /// Its wall time by the caller's clock \[s\].
    pub wall: f64,
    /// The time \[s\] it was stopped at by its [`Stop`], if it was.
    pub stopped_at: Option<f64>,
}

/// The reference of a [`Stop`].
#[derive(Debug, Clone, Copy)]
pub enum Against<'a> {
    /// The run of another job of the same batch (by index); the check
    /// starts when that run has finished (without failure), catching up on
    /// the rows recorded until then.
    Job(usize),
    /// A run made before.
    Run(&'a SimResult),
}

/// Stop a run once its change against `against` exceeds `above`.
#[derive(Debug, Clone, Copy)]
pub struct Stop<'a> {
    /// The reference run.
    pub against: Against<'a>,
    /// The bound on the largest relative change \[-\].
    pub above: f64,
}

/// One run to make.
#[derive(Debug, Clone, Copy)]
pub struct Job<'a> {
    /// The model.
    pub mech: &'a Mechanism,
    /// When to stop it early, if ever.
    pub stop: Option<Stop<'a>>,
}

/// Run every mechanism of `mechs` to its end (no shapes recorded) on
/// `threads` threads; `clock` returns seconds.
pub fn run_all(
    mechs: &[Mechanism],
    threads: usize,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Vec<Outcome> {
    let jobs: Vec<Job<'_>> = mechs.iter().map(|mech| Job { mech, stop: None }).collect();
    let order: Vec<usize> = (0..jobs.len()).collect();
    run_jobs(&jobs, &order, threads, clock)
}

/// Run every job (no shapes recorded) on `threads` threads (at least 1, at
/// most one per job), starting them in the order `order` (indices into
/// `jobs`, each once); the outcomes come back in `jobs` order. `clock`
/// returns seconds.
pub fn run_jobs(
    jobs: &[Job<'_>],
    order: &[usize],
    threads: usize,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Vec<Outcome> {
    let next = AtomicUsize::new(0);
    let slots: Vec<OnceLock<Outcome>> = jobs.iter().map(|_| OnceLock::new()).collect();
    let work = || {
        while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
            run_one(jobs, &slots, i, clock);
        }
    };
    let threads = threads.clamp(1, order.len().max(1));
    std::thread::scope(|s| {
        for _ in 1..threads {
            s.spawn(work);
        }
        work();
    });
    slots
        .into_iter()
        .map(|s| {
            s.into_inner().unwrap_or_else(|| Outcome {
                result: Err(SetupError {
                    message: "the run's thread panicked".into(),
                    origins: Vec::new(),
                    hint: "report this as a bug".into(),
                }),
                wall: 0.0,
                stopped_at: None,
            })
        })
        .collect()
}

/// Run job `i` into its slot.
fn run_one(
    jobs: &[Job<'_>],
    slots: &[OnceLock<Outcome>],
    i: usize,
    clock: &(dyn Fn() -> f64 + Sync),
) {
    let Some(job) = jobs.get(i) else {
        return;
    };
    let t0 = clock();
    let mut watch = job.stop.map(|s| Watch::new(s, slots));
    let result = match watch.as_mut() {
        Some(w) => transient::run(job.mech, &RunOptions::default(), w),
        None => transient::run(job.mech, &RunOptions::default(), &mut ()),
    };
    let wall = clock() - t0;
    let stopped_at = watch.and_then(|w| w.stopped_at);
    if let Some(s) = slots.get(i) {
        let _ = s.set(Outcome {
            result,
            wall,
            stopped_at,
        });
    }
}

/// The early-stop check of one run: the rows not yet compared (kept until
/// the reference is there), and per compared column the largest difference
/// from the reference so far.
struct Watch<'a> {
    stop: Stop<'a>,
    slots: &'a [OnceLock<Outcome>],
    pending: Vec<(f64, Vec<f64>)>,
    /// Per column, the divisor of its change (`None`: not compared), set
    /// once the reference is there.
    divisors: Option<Vec<Option<f64>>>,
    worst: Vec<f64>,
    stopped_at: Option<f64>,
}

impl<'a> Watch<'a> {
    fn new(stop: Stop<'a>, slots: &'a [OnceLock<Outcome>]) -> Self {
        Watch {
            stop,
            slots,
            pending: Vec::new(),
            divisors: None,
            worst: Vec::new(),
            stopped_at: None,
        }
    }

    /// The reference run, once it has finished without failure.
    fn reference(&self) -> Option<&'a SimResult> {
        let r = match self.stop.against {
            Against::Run(r) => r,
            Against::Job(j) => self.slots.get(j)?.get()?.result.as_ref().ok()?,
        };
        (r.failure.is_none() && !r.interrupted).then_some(r)
    }
}

impl Observer for Watch<'_> {
    fn on_row(&mut self, t: f64, row: &[f64]) -> ControlFlow<()> {
        self.pending.push((t, row.to_vec()));
        let Some(b) = self.reference() else {
            return ControlFlow::Continue(());
        };
        let div = self.divisors.get_or_insert_with(|| divisors(b));
        self.worst.resize(div.len(), 0.0);
        for (t, row) in self.pending.drain(..) {
            for (c, d) in div.iter().enumerate() {
                if d.is_none() {
                    continue;
                }
                if let (Some(g), Some(x)) = (interpolate(b, c, t), row.get(c)) {
                    let e = (x - g).abs();
                    if e.is_finite() {
                        self.worst[c] = self.worst[c].max(e);
                    }
                }
            }
        }
        let largest = div
            .iter()
            .zip(&self.worst)
            .filter_map(|(d, &w)| d.map(|d| if d > 0.0 { w / d } else { w }))
            .fold(0.0f64, f64::max);
        if largest > self.stop.above {
            self.stopped_at = Some(t);
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}
