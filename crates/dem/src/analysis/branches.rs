//! A run cut into the pieces the chemical analysis reads: mechanical
//! branches (loading or unloading, by the direction of e) and chemical steps
//! (one per monotonic δ0 ramp), in record order.
//!
//! The preparation stages (deposition to relaxation) precede the first
//! oedometric stage (`uniaxial`) and are left out. Consecutive stages of the
//! same direction form one branch. Consecutive chemical records form one
//! step until δ0 turns back, so a cycle of two stages both named `chemical`
//! gives two steps.

use crate::protocol::curve::{CHEMICAL_STAGE, Curve, CurveRecord, UNIAXIAL_STAGE};
use std::ops::Range;

/// Which way a mechanical branch goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// e falls: the sample is compressed.
    Loading,
    /// e rises: the sample swells as it is unloaded.
    Unloading,
}

/// Which way a chemical step changes the pore fluid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FluidChange {
    /// δ0 rises: distilled water → NaCl (thesis "Sa").
    Salinisation,
    /// δ0 falls: NaCl → distilled water (thesis "Des").
    Desalinisation,
}

/// One piece of the run: a range of record indices.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Piece {
    /// A mechanical branch.
    Branch(Direction, Range<usize>),
    /// A chemical step.
    Chemical(FluidChange, Range<usize>),
}

impl Piece {
    /// The records of the piece.
    pub fn range(&self) -> &Range<usize> {
        match self {
            Piece::Branch(_, r) | Piece::Chemical(_, r) => r,
        }
    }
}

/// Index of the first oedometric record (0 if no stage is named `uniaxial`).
fn oedometric_start(records: &[CurveRecord]) -> usize {
    records
        .iter()
        .position(|r| r.stage == UNIAXIAL_STAGE)
        .unwrap_or(0)
}

/// Ranges of consecutive records with equal stage names, from `start`.
fn stage_runs(records: &[CurveRecord], start: usize) -> Vec<Range<usize>> {
    let mut runs: Vec<Range<usize>> = Vec::new();
    for i in start..records.len() {
        match runs.last_mut() {
            Some(run) if records[run.start].stage == records[i].stage => run.end = i + 1,
            _ => runs.push(i..i + 1),
        }
    }
    runs
}

/// A chemical run split where δ0 turns back; records at a constant δ0 (the
/// settling at the target) stay with the ramp before them.
fn chemical_steps(records: &[CurveRecord], run: Range<usize>, before: f64) -> Vec<Piece> {
    let mut steps = Vec::new();
    let mut current: Option<(FluidChange, Range<usize>)> = None;
    let mut previous = before;
    for i in run.clone() {
        let d = records[i].delta0 - previous;
        previous = records[i].delta0;
        let change = if d > 0.0 {
            Some(FluidChange::Salinisation)
        } else if d < 0.0 {
            Some(FluidChange::Desalinisation)
        } else {
            None
        };
        match (&mut current, change) {
            (Some((c, r)), Some(now)) if *c != now => {
                steps.push(Piece::Chemical(*c, r.clone()));
                current = Some((now, i..i + 1));
            }
            (Some((_, r)), _) => r.end = i + 1,
            (None, now) => current = Some((now.unwrap_or(FluidChange::Salinisation), i..i + 1)),
        }
    }
    steps.extend(current.map(|(c, r)| Piece::Chemical(c, r)));
    steps
}

fn direction(
    records: &[CurveRecord],
    run: &Range<usize>,
    before: Option<&CurveRecord>,
) -> Direction {
    let first = before.unwrap_or(&records[run.start]).e;
    if records[run.end - 1].e <= first {
        Direction::Loading
    } else {
        Direction::Unloading
    }
}

/// The pieces of `curve` in record order.
pub fn pieces(curve: &Curve) -> Vec<Piece> {
    let records = &curve.records;
    let start = oedometric_start(records);
    let mut out: Vec<Piece> = Vec::new();
    for run in stage_runs(records, start) {
        let before = run.start.checked_sub(1).map(|i| &records[i]);
        if records[run.start].stage == CHEMICAL_STAGE {
            let delta0_before = before.map_or(records[run.start].delta0, |r| r.delta0);
            out.extend(chemical_steps(records, run, delta0_before));
            continue;
        }
        let dir = direction(records, &run, before.filter(|_| run.start > start));
        match out.last_mut() {
            Some(Piece::Branch(d, r)) if *d == dir => r.end = run.end,
            _ => out.push(Piece::Branch(dir, run)),
        }
    }
    out
}
