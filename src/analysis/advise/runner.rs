//! Independent runs on a pool of threads: each job is simulated on its own,
//! `threads` at a time, taken in the order given (the caller puts the
//! longest first), and the results come back in input order. The clock is
//! the caller's (the library reads none).
//!
//! A job may stop early ([`Stop`]): once its change ([`super::change`])
//! against a finished reference run exceeds a bound, the run is stopped
//! there. Its rows are then exactly the first rows of the full run, up to
//! the first row whose change exceeds the bound (a run that went on while
//! its reference or bound was not there yet is cut back to that row, after
//! the pool if it ended before), so the stop does not depend on the
//! timing, and the change
//! of the stopped run is a lower bound of the full run's: the maximum over
//! fewer times, divided by the same peaks of the reference.
//!
//! A job's model may be decided only while the others run ([`Model::When`]:
//! the recommendation's first combination, guessed from the verdicts known
//! so far); a thread with nothing else to take waits for it.

use super::compare::divisors;
use crate::analysis::failure::SetupError;
use crate::analysis::study::interpolate;
use crate::analysis::transient::{self, Observer, RunOptions, SimResult};
use crate::model::Mechanism;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, OnceLock};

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

/// The finished runs of a batch so far, by job index.
pub type Slots = [OnceLock<Outcome>];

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

/// A bound read from the batch's finished runs: `None` while it is not
/// known yet (the rows wait, as for a running reference).
pub type Later<'a> = dyn Fn(&Slots) -> Option<f64> + Sync + 'a;

/// The bound of a [`Stop`].
#[derive(Clone, Copy)]
pub enum Above<'a> {
    /// Known before the run.
    Value(f64),
    /// Known once other runs of the batch have finished.
    Later(&'a Later<'a>),
}

impl std::fmt::Debug for Above<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Above::Value(v) => write!(f, "Value({v})"),
            Above::Later(_) => write!(f, "Later"),
        }
    }
}

/// Stop a run once its change against `against` exceeds `above`.
#[derive(Debug, Clone, Copy)]
pub struct Stop<'a> {
    /// The reference run.
    pub against: Against<'a>,
    /// The bound on the largest relative change \[-\].
    pub above: Above<'a>,
}

/// Whether a [`Model::When`] job can start.
#[derive(Debug, Clone, Copy)]
pub enum Ready<'a> {
    /// Not yet: asked again when another run finishes.
    Wait,
    /// Never: the job is not run (its outcome is `None`).
    Skip,
    /// Now, with this model.
    Run(&'a Mechanism),
}

/// A job's model decided from the batch's finished runs.
pub type Gate<'a> = dyn Fn(&Slots) -> Ready<'a> + Sync + 'a;

/// The model of a [`Job`].
#[derive(Clone, Copy)]
pub enum Model<'a> {
    /// Known before the batch.
    Given(&'a Mechanism),
    /// Decided while the batch runs (asked, in the job's turn, each time a
    /// thread looks for work).
    When(&'a Gate<'a>),
}

impl std::fmt::Debug for Model<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Model::Given(m) => write!(f, "Given({})", m.name),
            Model::When(_) => write!(f, "When"),
        }
    }
}

/// One run to make.
#[derive(Debug, Clone, Copy)]
pub struct Job<'a> {
    /// The model.
    pub mech: Model<'a>,
    /// When to stop it early, if ever.
    pub stop: Option<Stop<'a>>,
}

impl<'a> Job<'a> {
    /// A job of a known model.
    pub fn new(mech: &'a Mechanism, stop: Option<Stop<'a>>) -> Self {
        Job {
            mech: Model::Given(mech),
            stop,
        }
    }
}

/// Run every mechanism of `mechs` to its end (no shapes or stress peaks
/// recorded) on `threads` threads; `clock` returns seconds.
pub fn run_all(
    mechs: &[Mechanism],
    threads: usize,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Vec<Outcome> {
    let jobs: Vec<Job<'_>> = mechs.iter().map(|m| Job::new(m, None)).collect();
    let order: Vec<usize> = (0..jobs.len()).collect();
    run_jobs(&jobs, &order, threads, clock)
}

/// [`run_queue`], every job's outcome (a job not run: an error).
pub fn run_jobs(
    jobs: &[Job<'_>],
    order: &[usize],
    threads: usize,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Vec<Outcome> {
    run_queue(jobs, order, threads, clock)
        .into_iter()
        .map(|s| s.unwrap_or_else(super::not_run))
        .collect()
}

/// The pool's bookkeeping: per position of `order`, whether taken; the
/// runs in progress.
struct Pool {
    taken: Vec<bool>,
    running: usize,
}

/// Run every job (no shapes or stress peaks recorded: [`transient::run_rows`])
/// on `threads` threads (at least 1, at most one per job), a free thread
/// taking the first job of `order`
/// (indices into `jobs`, each once) not yet taken that can start; the
/// outcomes come back in `jobs` order (`None`: skipped by its
/// [`Model::When`], or never ready). `clock` returns seconds.
pub fn run_queue(
    jobs: &[Job<'_>],
    order: &[usize],
    threads: usize,
    clock: &(dyn Fn() -> f64 + Sync),
) -> Vec<Option<Outcome>> {
    let slots: Vec<OnceLock<Outcome>> = jobs.iter().map(|_| OnceLock::new()).collect();
    let pool = Mutex::new(Pool {
        taken: vec![false; order.len()],
        running: 0,
    });
    let finished = Condvar::new();
    let late: Vec<AtomicBool> = jobs.iter().map(|_| AtomicBool::new(false)).collect();
    let work = || loop {
        let Some((i, mech)) = take(jobs, order, &slots, &pool, &finished) else {
            finished.notify_all();
            return;
        };
        let _done = Done {
            pool: &pool,
            finished: &finished,
        };
        if run_one(jobs, &slots, i, mech, clock) {
            if let Some(l) = late.get(i) {
                l.store(true, Ordering::Relaxed);
            }
        }
    };
    let threads = threads.clamp(1, order.len().max(1));
    std::thread::scope(|s| {
        for _ in 1..threads {
            s.spawn(work);
        }
        work();
    });
    // a run that ended before its reference or bound was there: its stop
    // applied now, to its rows (as if it had been stopped there)
    let cuts: Vec<Option<f64>> = jobs
        .iter()
        .zip(&slots)
        .zip(&late)
        .map(|((job, slot), l)| {
            let r = slot.get()?.result.as_ref().ok()?;
            let mut w = Watch::new(job.stop.filter(|_| l.load(Ordering::Relaxed))?, &slots);
            let _ = r
                .times
                .iter()
                .zip(&r.rows)
                .skip(1)
                .try_for_each(|(&t, row)| w.on_row(t, row));
            w.stopped_at
        })
        .collect();
    let mut out: Vec<Option<Outcome>> = slots.into_iter().map(OnceLock::into_inner).collect();
    for (o, cut) in out.iter_mut().zip(cuts) {
        if let (Some(o), Some(t)) = (o.as_mut(), cut) {
            o.stopped_at = Some(t);
            if let Ok(r) = o.result.as_mut() {
                cut_back(r, t);
                r.interrupted = true;
            }
        }
    }
    out
}

/// `r`'s rows up to time `t` \[s\].
fn cut_back(r: &mut SimResult, t: f64) {
    let n = r.times.iter().take_while(|&&s| s <= t).count();
    r.times.truncate(n);
    r.rows.truncate(n);
}

/// A run ended (also by a panic: a waiting thread must not wait for it).
struct Done<'p> {
    pool: &'p Mutex<Pool>,
    finished: &'p Condvar,
}

impl Drop for Done<'_> {
    fn drop(&mut self) {
        if let Ok(mut p) = self.pool.lock() {
            p.running -= 1;
        }
        self.finished.notify_all();
    }
}

/// The next job for a free thread and its model, waiting while only
/// [`Model::When`] jobs are left that are not ready but may become so;
/// `None` when nothing is left to run.
fn take<'a>(
    jobs: &[Job<'a>],
    order: &[usize],
    slots: &Slots,
    pool: &Mutex<Pool>,
    finished: &Condvar,
) -> Option<(usize, &'a Mechanism)> {
    let mut p = pool.lock().ok()?;
    loop {
        let mut waiting = false;
        for (k, &i) in order.iter().enumerate() {
            if p.taken[k] {
                continue;
            }
            let ready = match jobs.get(i)?.mech {
                Model::Given(m) => Ready::Run(m),
                Model::When(g) => g(slots),
            };
            match ready {
                Ready::Wait => waiting = true,
                Ready::Skip => p.taken[k] = true,
                Ready::Run(m) => {
                    p.taken[k] = true;
                    p.running += 1;
                    return Some((i, m));
                }
            }
        }
        if !waiting || p.running == 0 {
            return None;
        }
        p = finished.wait(p).ok()?;
    }
}

/// Run job `i` (model `mech`) into its slot; true when it ended with rows
/// its stop could not check yet (the reference or the bound not there).
fn run_one(
    jobs: &[Job<'_>],
    slots: &Slots,
    i: usize,
    mech: &Mechanism,
    clock: &(dyn Fn() -> f64 + Sync),
) -> bool {
    let Some(job) = jobs.get(i) else {
        return false;
    };
    let t0 = clock();
    let mut watch = job.stop.map(|s| Watch::new(s, slots));
    let mut result = match watch.as_mut() {
        Some(w) => transient::run_rows(mech, &RunOptions::default(), w),
        None => transient::run_rows(mech, &RunOptions::default(), &mut ()),
    };
    let wall = clock() - t0;
    let stopped_at = watch.as_ref().and_then(|w| w.stopped_at);
    let unchecked = watch.is_some_and(|w| w.stopped_at.is_none() && !w.pending.is_empty());
    // rows made past the stop while the reference was still running
    if let (Some(t), Ok(r)) = (stopped_at, result.as_mut()) {
        cut_back(r, t);
    }
    if let Some(s) = slots.get(i) {
        let _ = s.set(Outcome {
            result,
            wall,
            stopped_at,
        });
    }
    unchecked
}
/// The early-stop check of one run: the rows not yet compared (kept until
/// the reference and the bound are there), and per compared column the
/// largest difference from the reference so far.
struct Watch<'a> {
    stop: Stop<'a>,
    slots: &'a Slots,
    pending: Vec<(f64, Vec<f64>)>,
    /// Per column, the divisor of its change (`None`: not compared), set
    /// once the reference is there.
    divisors: Option<Vec<Option<f64>>>,
    worst: Vec<f64>,
    stopped_at: Option<f64>,
}

impl<'a> Watch<'a> {
    fn new(stop: Stop<'a>, slots: &'a Slots) -> Self {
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

    /// The bound, once known.
    fn above(&self) -> Option<f64> {
        match self.stop.above {
            Above::Value(v) => Some(v),
            Above::Later(f) => f(self.slots),
        }
    }
}

impl Observer for Watch<'_> {
    fn on_row(&mut self, t: f64, row: &[f64]) -> ControlFlow<()> {
        self.pending.push((t, row.to_vec()));
        let (Some(b), Some(above)) = (self.reference(), self.above()) else {
            return ControlFlow::Continue(());
        };
        let div = self.divisors.get_or_insert_with(|| divisors(b));
        self.worst.resize(div.len(), 0.0);
        // row by row: the stop is the first row out, however late the
        // reference came
        for (s, row) in self.pending.drain(..) {
            for (c, d) in div.iter().enumerate() {
                if d.is_none() {
                    continue;
                }
                if let (Some(g), Some(x)) = (interpolate(b, c, s), row.get(c)) {
                    let e = (x - g).abs();
                    if e.is_finite() {
                        self.worst[c] = self.worst[c].max(e);
                    }
                }
            }
            let largest = div
                .iter()
                .zip(&self.worst)
                .filter_map(|(d, &w)| d.map(|d| if d > 0.0 { w / d } else { w }))
                .fold(0.0f64, f64::max);
            if largest > above {
                self.stopped_at = Some(s);
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }
}
