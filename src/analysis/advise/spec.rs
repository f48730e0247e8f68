//! The recommendation's first combination, started before every verdict
//! is in: the cheaper choice of every item already judged negligible (but
//! those the summed-change budget switches back, as `recommend.rs` does),
//! the richer one of every item judged needed *or not judged yet* (a guess).
//! It starts once one item is known negligible (before that the guess is
//! the richest model itself) and runs beside the remaining toggles, stopped
//! against the richest model's run like any combination; the
//! recommendation uses its run only if, with every verdict in, it is the
//! first combination after all (`recommend.rs`), so the advice is the same
//! whatever the timing: a wrong guess only costs its run.

use super::recommend::within_sum;
use super::runner::{Ready, Slots};
use super::{change, failure_words, Toggle, Verdict};
use crate::model::Mechanism;
use std::sync::OnceLock;

/// A toggle's verdict and its per-column change.
type Judged = (Verdict, Vec<(String, f64)>);

/// The toggles' verdicts as their runs come in.
pub(super) struct Verdicts<'a> {
    toggles: &'a [Toggle],
    /// Per toggle, the index of its run or why it is not run.
    runs: &'a [Result<usize, String>],
    rel: f64,
    /// Per toggle, its verdict and per-column change once its run is in.
    known: Vec<OnceLock<Judged>>,
}

impl<'a> Verdicts<'a> {
    pub(super) fn new(toggles: &'a [Toggle], runs: &'a [Result<usize, String>], rel: f64) -> Self {
        Verdicts {
            toggles,
            runs,
            rel,
            known: toggles.iter().map(|_| OnceLock::new()).collect(),
        }
    }

    /// Toggle `k`'s verdict (as `advise` judges it) and change once its
    /// run and the file's run (slot 0) are in.
    fn verdict(&self, k: usize, slots: &Slots) -> Option<&Judged> {
        if let Some(v) = self.known[k].get() {
            return Some(v);
        }
        let v = match &self.runs[k] {
            Err(_) => (Verdict::Skipped, Vec::new()),
            Ok(i) => {
                let base = slots.first()?.get()?.result.as_ref().ok()?;
                let o = slots.get(*i)?.get()?;
                let failed = failure_words(&o.result).is_some();
                match o.result.as_ref().ok().and_then(|r| change(r, base)) {
                    Some(c) if !failed && c.max() > self.rel => (Verdict::Needed, c.columns),
                    Some(c) if !failed => (Verdict::Negligible, c.columns),
                    _ => (Verdict::Failed, Vec::new()),
                }
            }
        };
        Some(self.known[k].get_or_init(|| v))
    }

    /// Whether the early combination can start, and its model (kept in
    /// `cell`): skipped when the file's run failed, an item whose file
    /// choice is the cheaper one failed (the richest model keeps that
    /// choice: it is then not the one run beside) or the guess is a model
    /// run anyway (the late combination covers what the guess misses;
    /// waiting for more verdicts there measured no better); waiting while
    /// no item is known negligible.
    pub(super) fn gate<'b>(
        &self,
        m: &Mechanism,
        mechs: &[Mechanism],
        slots: &Slots,
        cell: &'b OnceLock<Mechanism>,
    ) -> Ready<'b> {
        match slots.first().and_then(OnceLock::get) {
            None => return Ready::Wait,
            Some(o) if failure_words(&o.result).is_some() => return Ready::Skip,
            Some(_) => {}
        }
        let known: Vec<Option<&Judged>> = (0..self.toggles.len())
            .map(|k| self.verdict(k, slots))
            .collect();
        let vs: Vec<Option<Verdict>> = known.iter().map(|v| v.map(|v| v.0)).collect();
        let cheap_failed = self
            .toggles
            .iter()
            .zip(&vs)
            .any(|(t, v)| *v == Some(Verdict::Failed) && !t.is_rich(m));
        if cheap_failed {
            return Ready::Skip;
        }
        if !vs.contains(&Some(Verdict::Negligible)) {
            return if vs.contains(&None) {
                Ready::Wait
            } else {
                Ready::Skip
            };
        }
        let mut guess = m.clone();
        for (t, v) in self.toggles.iter().zip(&vs) {
            match v {
                Some(Verdict::Needed) | None => t.set(&mut guess, true),
                Some(Verdict::Negligible) => t.set(&mut guess, false),
                Some(Verdict::Skipped | Verdict::Failed) => {}
            }
        }
        let cands: Vec<(Toggle, &[(String, f64)])> = self
            .toggles
            .iter()
            .zip(&known)
            .filter_map(|(t, v)| match v {
                Some((Verdict::Negligible, c)) => Some((*t, c.as_slice())),
                _ => None,
            })
            .collect();
        within_sum(&mut guess, &cands, self.rel);
        if mechs.contains(&guess) {
            return Ready::Skip;
        }
        Ready::Run(cell.get_or_init(|| guess))
    }

    /// The first combination once every verdict is in, when the early one
    /// (`early`) guessed otherwise: it then runs in the pool beside the
    /// numerical checks rather than after them (its model kept in `cell`).
    pub(super) fn gate_late<'b>(
        &self,
        m: &Mechanism,
        mechs: &[Mechanism],
        slots: &Slots,
        cell: &'b OnceLock<Mechanism>,
        early: &OnceLock<Mechanism>,
    ) -> Ready<'b> {
        if (0..self.toggles.len()).any(|k| self.verdict(k, slots).is_none()) {
            return if slots
                .first()
                .and_then(OnceLock::get)
                .is_some_and(|o| failure_words(&o.result).is_some())
            {
                Ready::Skip
            } else {
                Ready::Wait
            };
        }
        match self.gate(m, mechs, slots, cell) {
            Ready::Run(g) if early.get() == Some(g) => Ready::Skip,
            r => r,
        }
    }
}
