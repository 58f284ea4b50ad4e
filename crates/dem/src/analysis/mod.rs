//! Chemical-loading analysis of one run (thesis ch. 5, tables 5.1–5.5):
//! compression lines before and after the fluid change, the void-ratio
//! changes of each chemical step, and the stresses σ0' and σC'.
//!
//! Definitions (σ is the vertical effective stress σ_zz; lines in e–log10 σ
//! with σ0 = 1 kPa, see [`line`]):
//! - NCL before: least squares over the later half (by records, i.e. by
//!   strain) of the last loading branch before the first chemical step: λ0
//!   and N0 (the later half leaves out the elastic reloading after the
//!   relaxation stage);
//! - NCL after: the same over the first loading branch after the last
//!   chemical step: λ and N, the values the thesis tabulates (its cycles end
//!   in the preparation fluid with λ close to that fluid's, its single changes
//!   with λ close to the new fluid's);
//! - κ: least squares over the whole of the last unloading branch;
//! - Δe, Δe_m, Δe_M of a step: last record of the step minus the record just
//!   before it; the total runs from before the first step to the end of the last.
//!   Δe_m and Δe_M are reported from the aggregates' gyration volumes
//!   (`e_micro_gyration`), the measure `tests/dem/protocol_chemical.rs` trusts:
//!   eq. 3.1's spheres follow a cluster's outermost particles, so within a
//!   control run whose δ0 never changes they drift by more than the fluid's
//!   effect, and on a small desalinised sample they give the wrong sign.
//!   The eq.-3.1 changes are kept beside them, labelled, for comparison
//!   with the thesis, which used eq. 3.1;
//! - σ0': mean σ_zz over the chemical records (the servo holds it);
//! - σC': where the loading after the change rejoins a virgin line, by the
//!   Casagrande construction: the intersection of the reloading line (least
//!   squares over the first quarter of that branch's records) with the NCL
//!   after. A reloading line at least 90 % as steep as the NCL is already on
//!   it, so σC' is the branch's first stress; an intersection beyond the
//!   branch means the loading never rejoined (none). The thesis's table row
//!   "σ0'/σC'" holds σC'/σ0' (2734/1633 = 1.674), which is what we report.

pub mod branches;
pub mod line;
pub mod oedometer;
pub mod table;

use crate::protocol::curve::{Curve, CurveRecord};
use branches::{Direction, FluidChange, Piece, pieces};
use line::CompressionLine;
use std::ops::Range;

/// Fraction of a loading branch's records, from its end, fitted as its NCL.
pub const NCL_UPPER_FRACTION: f64 = 0.5;
/// Fraction of the branch after the change, from its start, fitted as the reloading line.
pub const RELOADING_LOWER_FRACTION: f64 = 0.25;
/// A reloading line this fraction as steep as the NCL counts as on it.
const ON_VIRGIN_LINE: f64 = 0.9;

/// Changes of the total, micro and macro void ratios.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VoidRatioChange {
    /// Δe.
    pub e: f64,
    /// Δe_m (inside the aggregates), aggregate volumes from their gyration
    /// ellipsoids: the measure reported (see the module documentation).
    pub e_micro: f64,
    /// Δe_M (between the aggregates), with the same volumes:
    /// (1 + e_M) = (1 + e)/(1 + e_m).
    pub e_macro: f64,
    /// Δe_m with eq. 3.1's aggregate volumes (the thesis's measure).
    pub e_micro_eq31: f64,
    /// Δe_M with eq. 3.1's aggregate volumes.
    pub e_macro_eq31: f64,
}

/// e_M from e and e_m: the aggregates' share of the box, (1 + e)/(1 + e_m) − 1.
fn macro_of(e: f64, e_micro: f64) -> f64 {
    (1.0 + e) / (1.0 + e_micro) - 1.0
}

impl VoidRatioChange {
    fn between(from: &CurveRecord, to: &CurveRecord) -> Self {
        Self {
            e: to.e - from.e,
            e_micro: to.e_micro_gyration - from.e_micro_gyration,
            e_macro: macro_of(to.e, to.e_micro_gyration) - macro_of(from.e, from.e_micro_gyration),
            e_micro_eq31: to.e_micro - from.e_micro,
            e_macro_eq31: to.e_macro - from.e_macro,
        }
    }
}

/// One monotonic δ0 ramp.
#[derive(Clone, Debug, PartialEq)]
pub struct ChemicalStep {
    /// Salinisation or desalinisation.
    pub change: FluidChange,
    /// δ0 before the step.
    pub delta0_from: f64,
    /// δ0 at its end.
    pub delta0_to: f64,
    /// Mean σ_zz over the step [Pa].
    pub sigma_zz_mean_pa: f64,
    /// Largest |σ_zz − mean| over the step relative to the mean.
    pub sigma_zz_spread: f64,
    /// The void-ratio changes.
    pub change_of: VoidRatioChange,
    /// Indices of its records in the curve.
    pub records: Range<usize>,
}

/// Everything tables 5.1–5.5 report for one run.
#[derive(Clone, Debug, PartialEq)]
pub struct ChemicalAnalysis {
    /// The NCL before the first fluid change (λ0, N0).
    pub ncl_before: Option<CompressionLine>,
    /// The NCL after the last fluid change (λ, N).
    pub ncl_after: Option<CompressionLine>,
    /// The unloading line (κ).
    pub unloading: Option<CompressionLine>,
    /// The reloading line after the change used for σC'.
    pub reloading: Option<CompressionLine>,
    /// The chemical steps in order.
    pub steps: Vec<ChemicalStep>,
    /// From before the first step to the end of the last.
    pub total: VoidRatioChange,
    /// σ0' [Pa].
    pub sigma0_pa: f64,
    /// σC' [Pa], if the loading after the change rejoined a virgin line.
    pub sigma_c_pa: Option<f64>,
}

impl ChemicalAnalysis {
    /// σC'/σ0'.
    pub fn sigma_ratio(&self) -> Option<f64> {
        self.sigma_c_pa.map(|c| c / self.sigma0_pa)
    }
}

/// Why a curve has no chemical analysis.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AnalysisError {
    /// No record belongs to a chemical stage.
    #[error("the curve has no `chemical` stage records; expected a chemical-loading run")]
    NoChemicalStage,
}

/// (σ_zz, e) of the positive-stress records in the fraction `[lo, hi]` of
/// `range` by record order (0 = its first record, 1 = its last). Records are
/// equally spaced in strain, so this is a strain window; on a clean
/// compression line it is also a log σ window, and unlike one it is not
/// stretched by the stress spikes of a small sample.
fn window(records: &[CurveRecord], range: &Range<usize>, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let last = (range.len().max(2) - 1) as f64;
    records[range.clone()]
        .iter()
        .enumerate()
        .filter(|(i, r)| (lo..=hi).contains(&(*i as f64 / last)) && r.sigma_zz_pa > 0.0)
        .map(|(_, r)| (r.sigma_zz_pa, r.e))
        .collect()
}

fn ncl(records: &[CurveRecord], range: &Range<usize>) -> Option<CompressionLine> {
    CompressionLine::fit(&window(records, range, 1.0 - NCL_UPPER_FRACTION, 1.0))
}

/// σC' of the loading branch `range` after the change (see the module docs).
fn rejoining_stress(
    records: &[CurveRecord],
    range: &Range<usize>,
    ncl: &CompressionLine,
    reloading: &CompressionLine,
) -> Option<f64> {
    let stresses = || {
        records[range.clone()]
            .iter()
            .map(|r| r.sigma_zz_pa)
            .filter(|s| *s > 0.0)
    };
    let lowest = stresses().fold(f64::MAX, f64::min);
    let highest = stresses().fold(f64::MIN, f64::max);
    if reloading.slope >= ON_VIRGIN_LINE * ncl.slope {
        return Some(lowest);
    }
    let at = reloading.intersection_pa(ncl)?;
    (at <= highest).then_some(at.max(lowest))
}

/// The analysis of a chemical-loading run.
pub fn analyse(curve: &Curve) -> Result<ChemicalAnalysis, AnalysisError> {
    let records = &curve.records;
    let pieces = pieces(curve);
    let chemical: Vec<usize> = pieces
        .iter()
        .enumerate()
        .filter(|(_, p)| matches!(p, Piece::Chemical(..)))
        .map(|(i, _)| i)
        .collect();
    let (Some(&first), Some(&last)) = (chemical.first(), chemical.last()) else {
        return Err(AnalysisError::NoChemicalStage);
    };
    let before = |r: &Range<usize>| &records[r.start.saturating_sub(1)];
    let steps: Vec<ChemicalStep> = pieces[first..=last]
        .iter()
        .filter_map(|p| match p {
            Piece::Chemical(change, r) => Some(step(records, *change, r.clone(), before(r))),
            Piece::Branch(..) => None,
        })
        .collect();
    let start = before(pieces[first].range());
    let end = &records[pieces[last].range().end - 1];
    let loading = |p: &&Piece| matches!(p, Piece::Branch(Direction::Loading, _));
    let ncl_before = pieces[..first]
        .iter()
        .rfind(loading)
        .and_then(|p| ncl(records, p.range()));
    let after = pieces[last + 1..].iter().find(loading).map(Piece::range);
    let ncl_after = after.and_then(|r| ncl(records, r));
    let reloading = after
        .and_then(|r| CompressionLine::fit(&window(records, r, 0.0, RELOADING_LOWER_FRACTION)));
    let sigma_c_pa = match (after, &ncl_after, &reloading) {
        (Some(r), Some(n), Some(l)) => rejoining_stress(records, r, n, l),
        _ => None,
    };
    let unloading = pieces
        .iter()
        .rfind(|p| matches!(p, Piece::Branch(Direction::Unloading, _)))
        .and_then(|p| {
            let r = p.range();
            CompressionLine::fit(&window(records, r, 0.0, 1.0))
        });
    let chemical_records: Vec<&CurveRecord> = steps
        .iter()
        .flat_map(|s| &records[s.records.clone()])
        .collect();
    let sigma0_pa =
        chemical_records.iter().map(|r| r.sigma_zz_pa).sum::<f64>() / chemical_records.len() as f64;
    Ok(ChemicalAnalysis {
        ncl_before,
        ncl_after,
        unloading,
        reloading,
        steps,
        total: VoidRatioChange::between(start, end),
        sigma0_pa,
        sigma_c_pa,
    })
}

fn step(
    records: &[CurveRecord],
    change: FluidChange,
    range: Range<usize>,
    before: &CurveRecord,
) -> ChemicalStep {
    let own = &records[range.clone()];
    let last = &own[own.len() - 1];
    let mean = own.iter().map(|r| r.sigma_zz_pa).sum::<f64>() / own.len() as f64;
    let spread = own
        .iter()
        .map(|r| (r.sigma_zz_pa - mean).abs() / mean.abs())
        .fold(0.0, f64::max);
    ChemicalStep {
        change,
        delta0_from: before.delta0,
        delta0_to: last.delta0,
        sigma_zz_mean_pa: mean,
        sigma_zz_spread: spread,
        change_of: VoidRatioChange::between(before, last),
        records: range,
    }
}
