//! The chemical-loading analysis on synthetic curves made of exact straight
//! lines in e–log10 σ, so that every tabulated quantity is known in closed
//! form. Tolerances: exact lines leave only rounding (1e-9 in e, relative
//! 1e-9 in stress) unless stated.

use smectite_dem::analysis::branches::FluidChange;
use smectite_dem::analysis::line::log_stress;
use smectite_dem::analysis::{AnalysisError, analyse, table};
use smectite_dem::protocol::curve::{CHEMICAL_STAGE, Curve, CurveRecord, UNIAXIAL_STAGE};

const DW: f64 = 0.123;
const NACL: f64 = 0.251;

/// Builds a curve record by record, e_m and e_M following e by fixed shares.
struct Builder {
    curve: Curve,
    delta0: f64,
}

impl Builder {
    fn new(delta0: f64) -> Self {
        Self {
            curve: Curve::default(),
            delta0,
        }
    }

    fn push(&mut self, stage: &str, sigma_kpa: f64, e: f64, e_micro: f64) {
        let step = self.curve.records.len() as u64 * 1000;
        self.curve.records.push(CurveRecord {
            stage: stage.into(),
            step,
            time_s: step as f64 * 1e-8,
            e,
            e_macro: (1.0 + e) / (1.0 + e_micro) - 1.0,
            e_micro,
            e_micro_gyration: e_micro,
            sigma_xx_pa: sigma_kpa * 500.0,
            sigma_yy_pa: sigma_kpa * 500.0,
            sigma_zz_pa: sigma_kpa * 1e3,
            sigma_mean_pa: sigma_kpa * 2e3 / 3.0,
            ke_over_ue: 1e-7,
            inertia_number: 1e-5,
            coordination: 6.0,
            delta0: self.delta0,
        });
    }

    fn last(&self) -> &CurveRecord {
        self.curve.records.last().unwrap()
    }

    /// A loading or unloading path from the last record's stress to `to_kpa`
    /// (`n` records, geometric in σ) along the bilinear path: slope `first`
    /// up to `kink_kpa`, `then` beyond it; e_m constant.
    #[allow(clippy::too_many_arguments)]
    fn path(&mut self, stage: &str, to_kpa: f64, n: usize, first: f64, kink_kpa: f64, then: f64) {
        let (s0, e0, em) = {
            let r = self.last();
            (r.sigma_zz_pa / 1e3, r.e, r.e_micro)
        };
        let x0 = log_stress(s0 * 1e3);
        let xk = log_stress(kink_kpa * 1e3);
        for i in 1..=n {
            let s = s0 * (to_kpa / s0).powf(i as f64 / n as f64);
            let x = log_stress(s * 1e3);
            let e = if (x - x0).abs() <= (xk - x0).abs() {
                e0 - first * (x - x0)
            } else {
                e0 - first * (xk - x0) - then * (x - xk)
            };
            self.push(stage, s, e, em);
        }
    }

    /// A δ0 ramp to `to` at the current stress (σ alternating ±1 %), e and e_m
    /// changing linearly by `de` and `dem`, then three settled records, the
    /// last at the held stress itself (the mean over the step is exact).
    fn chemical(&mut self, to: f64, de: f64, dem: f64) {
        let (s, e0, em0, d0) = {
            let r = self.last();
            (r.sigma_zz_pa / 1e3, r.e, r.e_micro, r.delta0)
        };
        let n = 20;
        for i in 1..=n {
            let t = i as f64 / n as f64;
            self.delta0 = d0 * (to / d0).powf(t);
            let wobble = if i % 2 == 0 { 1.01 } else { 0.99 };
            self.push(CHEMICAL_STAGE, s * wobble, e0 + de * t, em0 + dem * t);
        }
        let (e, em) = (self.last().e, self.last().e_micro);
        for wobble in [1.01, 0.99, 1.0] {
            self.push(CHEMICAL_STAGE, s * wobble, e, em);
        }
    }
}

/// Preparation records (left out of the analysis) and the first oedometric point.
fn prepared(delta0: f64, e_at_200: f64) -> Builder {
    let mut b = Builder::new(delta0);
    b.push("isotropic", 50.0, 1.3, 0.5);
    b.push("relaxation", 10.0, 1.2, 0.5);
    b.push(UNIAXIAL_STAGE, 200.0, e_at_200, 0.5);
    b
}

#[test]
fn single_salinisation_gives_both_lines_the_changes_and_the_casagrande_stress() {
    // Virgin line e = 2.5 − 0.5 x (x = log10 σ/kPa), joined at 400 kPa after
    // an elastic κ = 0.05 reload from 200 kPa; salinisation at 1600 kPa.
    let ncl0 = |s: f64| 2.5 - 0.5 * log_stress(s * 1e3);
    let e200 = ncl0(400.0) + 0.05 * (2f64).log10();
    let mut b = prepared(DW, e200);
    b.path(UNIAXIAL_STAGE, 1600.0, 30, 0.05, 400.0, 0.5);
    let e_before = b.last().e;
    let em_before = b.last().e_micro;
    b.chemical(NACL, -0.2, -0.13);
    // Reloading: κ = 0.05 up to 3200 kPa, then λ = 0.4 to 20 MPa in 40
    // records, geometric in σ. The kink (log10 2 = 0.301 above 1600 kPa) lies
    // between the first quarter of the records (records 1–10, up to
    // 10/40 · log10(20000/1600) = 0.274) and their later half (records 21–40,
    // from 0.576).
    b.path("reloading", 20000.0, 40, 0.05, 3200.0, 0.4);
    let a = analyse(&b.curve).unwrap();

    let before = a.ncl_before.unwrap();
    assert!((before.slope - 0.5).abs() < 1e-9 && (before.n - 2.5).abs() < 1e-9);
    let after = a.ncl_after.unwrap();
    let e_kink = e_before - 0.2 - 0.05 * 2f64.log10();
    let n_after = e_kink + 0.4 * log_stress(3.2e6);
    assert!((after.slope - 0.4).abs() < 1e-9, "{after:?}");
    assert!((after.n - n_after).abs() < 1e-9, "{after:?}");
    assert!((a.reloading.unwrap().slope - 0.05).abs() < 1e-9);
    assert!((a.sigma_c_pa.unwrap() / 3.2e6 - 1.0).abs() < 1e-9);
    // σ wobbles ±1 % about 1600 kPa and sums to 23 × 1600 kPa over the step.
    assert!((a.sigma0_pa / 1.6e6 - 1.0).abs() < 1e-12);
    assert!((a.sigma_ratio().unwrap() - 2.0).abs() < 1e-9);
    assert!(a.unloading.is_none());

    assert_eq!(a.steps.len(), 1);
    let s = &a.steps[0];
    assert_eq!(s.change, FluidChange::Salinisation);
    assert_eq!(
        (s.delta0_from, s.delta0_to),
        (DW, b.curve.records[s.records.end - 1].delta0)
    );
    assert!((s.delta0_to - NACL).abs() < 1e-12);
    assert!((s.sigma_zz_spread - 0.01).abs() < 1e-12);
    assert!((s.change_of.e + 0.2).abs() < 1e-9);
    assert!((s.change_of.e_micro + 0.13).abs() < 1e-9);
    // (1 + e) = (1 + e_m)(1 + e_M) fixes Δe_M.
    let macro_after = (1.0 + e_before - 0.2) / (1.0 + em_before - 0.13) - 1.0;
    let macro_before = (1.0 + e_before) / (1.0 + em_before) - 1.0;
    assert!((s.change_of.e_macro - (macro_after - macro_before)).abs() < 1e-9);
    assert_eq!(a.total, s.change_of);
}

#[test]
fn a_cycle_on_an_overconsolidated_sample_splits_at_the_turn_of_delta0() {
    let mut b = prepared(DW, 1.0);
    b.path(UNIAXIAL_STAGE, 2000.0, 30, 0.5, 200.0, 0.5);
    // Unloading with κ = 0.06 to 1100 kPa, then the cycle: both ramps are
    // stages named `chemical`, back to back.
    b.path("unloading", 1100.0, 10, 0.06, 1100.0, 0.06);
    b.chemical(NACL, -0.19, -0.131);
    b.chemical(DW, 0.181, 0.132);
    b.path("reloading", 20000.0, 40, 0.06, 2500.0, 0.45);
    let a = analyse(&b.curve).unwrap();

    assert_eq!(a.steps.len(), 2);
    let (s, d) = (&a.steps[0], &a.steps[1]);
    assert_eq!(s.change, FluidChange::Salinisation);
    assert_eq!(d.change, FluidChange::Desalinisation);
    assert!((s.change_of.e + 0.19).abs() < 1e-9);
    assert!((d.change_of.e - 0.181).abs() < 1e-9);
    assert!((d.change_of.e_micro - 0.132).abs() < 1e-9);
    // The total is the sum of the steps: −0.009 in e, 0.001 in e_m.
    assert!((a.total.e + 0.009).abs() < 1e-9);
    assert!((a.total.e_micro - 0.001).abs() < 1e-9);
    let kappa = a.unloading.unwrap();
    assert!((kappa.slope - 0.06).abs() < 1e-9, "{kappa:?}");
    assert!((a.ncl_before.unwrap().slope - 0.5).abs() < 1e-9);
    assert!((a.ncl_after.unwrap().slope - 0.45).abs() < 1e-9);
    assert!((a.sigma0_pa / 1.1e6 - 1.0).abs() < 1e-12);
}

#[test]
fn loading_that_is_plastic_at_once_rejoins_at_the_first_stress() {
    let mut b = prepared(NACL, 1.0);
    b.path(UNIAXIAL_STAGE, 2100.0, 30, 0.5, 200.0, 0.5);
    b.chemical(DW, 0.08, 0.075);
    // Desalinisation then loading straight down a λ = 0.7 line.
    b.path("reloading", 20000.0, 40, 0.7, 20000.0, 0.7);
    let first_after = b.curve.records.len() - 40;
    let a = analyse(&b.curve).unwrap();
    assert_eq!(a.steps[0].change, FluidChange::Desalinisation);
    assert!(a.steps[0].change_of.e > 0.0);
    let sigma_first = b.curve.records[first_after].sigma_zz_pa;
    assert_eq!(a.sigma_c_pa, Some(sigma_first));
    // The first reloading record is one geometric step, (20000/2100)^(1/40), above σ0'.
    let ratio = a.sigma_ratio().unwrap();
    assert!((ratio - (20000.0f64 / 2100.0).powf(1.0 / 40.0)).abs() < 1e-9);
}

#[test]
fn the_table_has_the_thesis_columns_and_a_curve_without_chemistry_is_refused() {
    let mut b = prepared(DW, 1.0);
    b.path(UNIAXIAL_STAGE, 1600.0, 20, 0.5, 200.0, 0.5);
    assert_eq!(analyse(&b.curve), Err(AnalysisError::NoChemicalStage));
    b.chemical(NACL, -0.2, -0.13);
    b.path("reloading", 9000.0, 20, 0.5, 200.0, 0.5);
    let rows = table::rows(&analyse(&b.curve).unwrap());
    let csv = table::csv(&rows);
    for key in [
        "lambda",
        "kappa",
        "N",
        "delta_e",
        "delta_e_micro",
        "delta_e_macro",
        "sigma0_kpa",
        "sigmaC_kpa",
    ] {
        assert!(
            csv.lines().any(|l| l.split(',').next() == Some(key)),
            "{key}"
        );
    }
    // κ is undefined without an unloading branch: an empty CSV value.
    assert!(csv.lines().any(|l| l == "kappa,"));
    assert!(csv.contains("step1_delta_e,-0.2"), "{csv}");
    let md = table::markdown(
        &["quantity", "value"],
        &rows
            .iter()
            .map(|r| (r.label.clone(), vec![r.value]))
            .collect::<Vec<_>>(),
    );
    assert!(md.contains("| Δe (total) | -0.200 |"), "{md}");
    assert!(md.contains("| κ (unloading) | – |"), "{md}");
}

#[test]
fn micro_void_ratio_changes_come_from_gyration_volumes_with_eq_3_1_beside_them() {
    // A salinisation where eq. 3.1's e_m drifts up by 0.05 while the
    // gyration e_m falls by 0.13: the table's thesis keys carry the
    // gyration change, the `_eq31` keys the other, each labelled.
    let mut b = prepared(DW, 1.0);
    b.path(UNIAXIAL_STAGE, 1600.0, 20, 0.5, 200.0, 0.5);
    b.chemical(NACL, -0.2, -0.13);
    let first_chemical = b
        .curve
        .records
        .iter()
        .position(|r| r.stage == CHEMICAL_STAGE)
        .unwrap();
    let em31_before = b.curve.records[first_chemical - 1].e_micro;
    for r in &mut b.curve.records[first_chemical..] {
        r.e_micro_gyration = r.e_micro;
        r.e_micro = em31_before + 0.05;
        r.e_macro = (1.0 + r.e) / (1.0 + r.e_micro) - 1.0;
    }
    b.path("reloading", 9000.0, 20, 0.5, 200.0, 0.5);
    let a = analyse(&b.curve).unwrap();
    let c = a.steps[0].change_of;
    assert!((c.e_micro + 0.13).abs() < 1e-9, "{c:?}");
    assert!((c.e_micro_eq31 - 0.05).abs() < 1e-9, "{c:?}");
    // Each measure's Δe_M closes (1 + e) = (1 + e_m)(1 + e_M) with its own e_m.
    let before = &b.curve.records[first_chemical - 1];
    let after = &b.curve.records[a.steps[0].records.end - 1];
    let e_macro = |e: f64, em: f64| (1.0 + e) / (1.0 + em) - 1.0;
    let gyration =
        e_macro(after.e, after.e_micro_gyration) - e_macro(before.e, before.e_micro_gyration);
    let eq31 = e_macro(after.e, after.e_micro) - e_macro(before.e, before.e_micro);
    assert!((c.e_macro - gyration).abs() < 1e-12 && (c.e_macro_eq31 - eq31).abs() < 1e-12);
    let rows = table::rows(&a);
    let value = |key: &str| rows.iter().find(|r| r.key == key).unwrap();
    assert!((value("delta_e_micro").value.unwrap() + 0.13).abs() < 1e-9);
    assert!((value("delta_e_micro_eq31").value.unwrap() - 0.05).abs() < 1e-9);
    assert!(value("delta_e_micro").label.contains("gyration"));
    assert!(value("delta_e_micro_eq31").label.contains("eq. 3.1"));
}
