//! Thesis §4.3.2: clusters compressed during compaction recover elastically
//! when the box is relaxed, because every intra-cluster contact sits on the
//! elastic branch of the hysteretic law after generation. That needs the
//! clusters to hold together: with the cohesive stiffness of table 4.5
//! (kc = 0.019 k2) the adhesion of a bond, kc δ0 ≈ 5e-5 N at r = 13.4 µm, is
//! below the inter-cluster forces of the compaction and the clusters spread
//! instead. Both behaviours are checked on a small sample (20 clusters of
//! 20, strain rates ×10, so each run takes seconds); the micro void ratio is
//! the gyration estimate, which follows a cluster's volume when its shape
//! changes (eq. 3.1 sees only the outermost particles).

use smectite_dem::protocol::curve::CurveRecord;

use crate::protocol_support;
use protocol_support::{run_job, small_job};

/// Micro void ratio (gyration) at the start of the compaction, its lowest
/// value during it, and at the end of the compaction and of the relaxation,
/// for a run with cohesion ratio `rk_c`.
struct MicroVoidRatio {
    before: f64,
    lowest: f64,
    compacted: f64,
    relaxed: f64,
}

fn micro_void_ratios(rk_c: f64) -> MicroVoidRatio {
    let mut job = small_job("febex-water", 20, 20, 11);
    job.parameters.set("rk_c", rk_c).unwrap();
    let out = run_job(&job);
    let micro = |stage: &str| -> Vec<f64> {
        out.curve
            .stage(stage)
            .map(|r: &CurveRecord| r.e_micro_gyration)
            .collect()
    };
    let (compaction, relaxation) = (micro("compaction"), micro("relaxation"));
    MicroVoidRatio {
        before: compaction[0],
        lowest: compaction.iter().cloned().fold(f64::INFINITY, f64::min),
        compacted: *compaction.last().unwrap(),
        relaxed: *relaxation.last().unwrap(),
    }
}

#[test]
fn cohesive_clusters_shrink_under_compaction_and_recover_when_relaxed() {
    // kc = k2 (rk_c = 1): compaction must lower e_m by at least 0.05 (this
    // sample shrinks by 0.11, 0.07 at strain rates ×3), and the relaxation
    // must give back at least 80 % of the decrease (it gives back more than
    // all of it: the thesis's "completely elastic recovery", plus some
    // loosening when bonds open as the box expands).
    let m = micro_void_ratios(1.0);
    let shrink = m.before - m.lowest;
    assert!(
        shrink > 0.05,
        "compaction did not shrink the clusters: e_m {} → {}",
        m.before,
        m.lowest
    );
    assert!(
        m.relaxed - m.lowest > 0.8 * shrink,
        "e_m recovered {:.4} of a {shrink:.4} decrease ({} → {} → {})",
        m.relaxed - m.lowest,
        m.before,
        m.lowest,
        m.relaxed
    );
}

#[test]
fn weakly_cohesive_clusters_spread_under_compaction() {
    // Table 4.5's kc = 0.019 k2: the clusters' gyration volume grows by more
    // than 0.05 while the box shrinks (this sample: +0.16), where the
    // cohesive clusters above shrink by as much.
    let m = micro_void_ratios(0.019);
    assert!(
        m.compacted > m.before + 0.05,
        "e_m {} → {}: the weak clusters were expected to spread",
        m.before,
        m.compacted
    );
}
