//! The recorded history of a protocol run and its CSV and JSON writers.
//! Other tools read `curve.csv` by column name, so the names are fixed.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// One sample of the run, taken every `sample_every` steps. `Default` is a
/// zeroed record with an empty stage name, for building curves by hand.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CurveRecord {
    /// Name of the stage this sample belongs to.
    pub stage: String,
    /// Step counted from the start of the protocol.
    pub step: u64,
    /// Simulated time [s].
    pub time_s: f64,
    /// Total void ratio e = V_box/V_solid − 1.
    pub e: f64,
    /// Macro void ratio e_M (between clusters), cluster volumes by eq. 3.1.
    pub e_macro: f64,
    /// Micro void ratio e_m (inside clusters), cluster volumes by eq. 3.1.
    pub e_micro: f64,
    /// Micro void ratio with cluster volumes from their gyration ellipsoids.
    pub e_micro_gyration: f64,
    /// Contact plus kinetic stress σ_xx [Pa], compressive positive.
    pub sigma_xx_pa: f64,
    /// σ_yy [Pa].
    pub sigma_yy_pa: f64,
    /// σ_zz [Pa].
    pub sigma_zz_pa: f64,
    /// Mean stress tr σ/3 [Pa].
    pub sigma_mean_pa: f64,
    /// Translational kinetic over elastic energy K/U; infinite without
    /// elastic energy (no contacts), written as an empty field / `null`.
    #[serde(with = "unbounded")]
    pub ke_over_ue: f64,
    /// Inertia number I = 2 r̄ |ε̇| / sqrt(σ_aa/ρ) on the fastest-strained
    /// axis a (thesis §3.2.2); infinite when the contact stress on that axis
    /// is not compressive, written as an empty field / `null`.
    #[serde(with = "unbounded")]
    pub inertia_number: f64,
    /// Mean number of contacts per particle.
    pub coordination: f64,
    /// Intra-cluster penetration depth max δ0 in force at this record (the
    /// pore-fluid chemistry; 0 for the single-porosity model, which has no
    /// intra-cluster law). Curves written before the column existed read as 0.
    #[serde(default)]
    pub delta0: f64,
}

/// A ratio that is infinite when its denominator vanishes. JSON has no
/// infinity (serde_json writes `null` and then refuses to read it back) and
/// CSV would write `inf`, so both files write the infinite value as missing
/// (an empty CSV field, JSON `null`) and read missing back as infinity.
mod unbounded {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(value: &f64, out: S) -> Result<S::Ok, S::Error> {
        match value.is_finite() {
            true => out.serialize_some(value),
            false => out.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(input: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(input)?.unwrap_or(f64::INFINITY))
    }
}

/// Reads one number of a record.
type Field = fn(&CurveRecord) -> f64;

/// A whole recorded run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Samples in step order.
    pub records: Vec<CurveRecord>,
}

/// Name of the oedometric stage, the one compared with experiments.
pub const UNIAXIAL_STAGE: &str = "uniaxial";

/// Name of a chemical-loading stage (thesis ch. 5): δ0 ramps while the stress
/// is held. A cycle has two such stages, there and back, both with this name;
/// the curve's `delta0` column tells them apart.
pub const CHEMICAL_STAGE: &str = "chemical";

impl Curve {
    /// The samples of one stage.
    pub fn stage<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a CurveRecord> + 'a {
        self.records.iter().filter(move |r| r.stage == name)
    }

    /// Writes one row per record with a header of the field names.
    pub fn write_csv(&self, out: impl Write) -> csv::Result<()> {
        let mut writer = csv::Writer::from_writer(out);
        for record in &self.records {
            writer.serialize(record)?;
        }
        writer.flush()?;
        Ok(())
    }

    /// Reads a curve written by [`Curve::write_csv`].
    pub fn read_csv(input: impl std::io::Read) -> csv::Result<Curve> {
        let records = csv::Reader::from_reader(input)
            .deserialize()
            .collect::<csv::Result<Vec<CurveRecord>>>()?;
        Ok(Curve { records })
    }

    /// Writes `curve.csv` and `curve.json` into `dir`.
    pub fn write_files(&self, dir: &Path) -> std::io::Result<()> {
        let csv_file = std::fs::File::create(dir.join("curve.csv"))?;
        self.write_csv(std::io::BufWriter::new(csv_file))
            .map_err(std::io::Error::other)?;
        let json_file = std::fs::File::create(dir.join("curve.json"))?;
        serde_json::to_writer(std::io::BufWriter::new(json_file), self)
            .map_err(std::io::Error::other)
    }

    /// Void ratio of the given stage at σ_zz = `sigma_pa`, linearly
    /// interpolated between the first pair of samples that brackets it.
    pub fn void_ratio_at_sigma_zz(&self, stage: &str, sigma_pa: f64) -> Option<f64> {
        let records: Vec<&CurveRecord> = self.stage(stage).collect();
        records.windows(2).find_map(|w| {
            let (a, b) = (w[0], w[1]);
            let (lo, hi) = (
                a.sigma_zz_pa.min(b.sigma_zz_pa),
                a.sigma_zz_pa.max(b.sigma_zz_pa),
            );
            (lo <= sigma_pa && sigma_pa <= hi && hi > lo).then(|| {
                a.e + (b.e - a.e) * (sigma_pa - a.sigma_zz_pa) / (b.sigma_zz_pa - a.sigma_zz_pa)
            })
        })
    }

    /// One line per stage and check for records no physical sample has: a
    /// negative macro void ratio (the aggregates' measured volumes exceed the
    /// box) or a negative σ_zz (tension along the loading axis). Stages that
    /// share a name (a chemical cycle's two legs) are reported together.
    pub fn meaningless_record_warnings(&self) -> Vec<String> {
        let mut stages: Vec<&str> = Vec::new();
        for r in &self.records {
            if !stages.contains(&r.stage.as_str()) {
                stages.push(&r.stage);
            }
        }
        let checks: [(&str, Field, &str); 2] = [
            (
                "e_M",
                |r| r.e_macro,
                "the aggregates' volumes exceed the box's",
            ),
            (
                "σ_zz [Pa]",
                |r| r.sigma_zz_pa,
                "tension along the loading axis",
            ),
        ];
        let mut warnings = Vec::new();
        for stage in stages {
            let records: Vec<&CurveRecord> = self.stage(stage).collect();
            for (name, value, meaning) in checks {
                let negative: Vec<&CurveRecord> =
                    records.iter().copied().filter(|r| value(r) < 0.0).collect();
                let Some(first) = negative.first() else {
                    continue;
                };
                let lowest = negative
                    .iter()
                    .map(|r| value(r))
                    .fold(f64::INFINITY, f64::min);
                warnings.push(format!(
                    "stage `{stage}`: {} of {} records have {name} < 0 (lowest {lowest:.3e}, \
                     first at step {}): {meaning}",
                    negative.len(),
                    records.len(),
                    first.step
                ));
            }
        }
        warnings
    }

    /// Mean σ_zz of the given stage's samples whose void ratio lies within
    /// `window` of `e`: the stress at a void ratio, averaged over the
    /// fluctuations of a small sample (the anchor of the stiffness scaling).
    pub fn mean_sigma_zz_near_void_ratio(&self, stage: &str, e: f64, window: f64) -> Option<f64> {
        let near: Vec<f64> = self
            .stage(stage)
            .filter(|r| (r.e - e).abs() <= window)
            .map(|r| r.sigma_zz_pa)
            .collect();
        (!near.is_empty()).then(|| near.iter().sum::<f64>() / near.len() as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(stage: &str, step: u64, e: f64, sigma_zz: f64) -> CurveRecord {
        CurveRecord {
            stage: stage.into(),
            step,
            time_s: step as f64 * 1e-9,
            e,
            e_macro: e / 2.0,
            e_micro: 0.3,
            e_micro_gyration: 0.31,
            sigma_xx_pa: 1.0,
            sigma_yy_pa: 2.0,
            sigma_zz_pa: sigma_zz,
            sigma_mean_pa: (3.0 + sigma_zz) / 3.0,
            ke_over_ue: 1e-6,
            inertia_number: 1e-4,
            coordination: 5.5,
            delta0: 0.123,
        }
    }

    #[test]
    fn csv_has_the_columns_other_tools_read_and_round_trips() {
        let curve = Curve {
            records: vec![
                record("isotropic", 10, 1.0, 100.0),
                record(UNIAXIAL_STAGE, 20, 0.9, 200.0),
            ],
        };
        let mut bytes = Vec::new();
        curve.write_csv(&mut bytes).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        for column in [
            "stage",
            "step",
            "e",
            "e_macro",
            "e_micro",
            "sigma_xx_pa",
            "sigma_yy_pa",
            "sigma_zz_pa",
            "ke_over_ue",
            "inertia_number",
            "coordination",
            "delta0",
        ] {
            assert!(header.contains(&column), "missing column {column}");
        }
        assert_eq!(text.lines().count(), 3);
        assert_eq!(Curve::read_csv(bytes.as_slice()).unwrap(), curve);
    }

    /// Infinite ratios (no contacts, no compressive stress) are written as
    /// missing in both files, CSV and JSON alike, and read back as infinite.
    #[test]
    fn infinite_ratios_are_missing_in_csv_and_json_and_read_back() {
        let mut loose = record("isotropic", 10, 1.0, 0.0);
        loose.inertia_number = f64::INFINITY;
        loose.ke_over_ue = f64::INFINITY;
        let curve = Curve {
            records: vec![loose, record(UNIAXIAL_STAGE, 20, 0.9, 200.0)],
        };
        let mut bytes = Vec::new();
        curve.write_csv(&mut bytes).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        let column = |name: &str| {
            let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            let at = header.iter().position(|c| *c == name).unwrap();
            let rows: Vec<String> = text
                .lines()
                .skip(1)
                .map(|l| l.split(',').nth(at).unwrap().to_string())
                .collect();
            rows
        };
        for (name, finite) in [("inertia_number", 1e-4), ("ke_over_ue", 1e-6)] {
            let rows = column(name);
            assert_eq!(rows[0], "", "{name}");
            assert_eq!(rows[1].parse::<f64>().unwrap(), finite, "{name}");
        }
        assert!(!text.contains("inf"), "CSV spells infinity: {text}");

        let json = serde_json::to_value(&curve).unwrap();
        let first = &json["records"][0];
        assert!(first["inertia_number"].is_null() && first["ke_over_ue"].is_null());
        assert_eq!(json["records"][1]["inertia_number"], 1e-4);

        let from_json: Curve = serde_json::from_value(json).unwrap();
        assert_eq!(from_json, curve);
        assert_eq!(Curve::read_csv(bytes.as_slice()).unwrap(), curve);
    }

    /// The README's `curve.csv` table documents every column the file has.
    #[test]
    fn readme_documents_every_curve_column() {
        let readme = include_str!("../../../../README.md");
        let mut bytes = Vec::new();
        Curve {
            records: vec![record(UNIAXIAL_STAGE, 20, 0.9, 200.0)],
        }
        .write_csv(&mut bytes)
        .unwrap();
        let text = String::from_utf8(bytes).unwrap();
        for column in text.lines().next().unwrap().split(',') {
            assert!(
                readme.contains(&format!("| `{column}` |")),
                "README has no row for curve.csv column `{column}`"
            );
        }
    }

    #[test]
    fn negative_macro_void_ratio_and_tension_are_warned_per_stage() {
        let mut tension = record(UNIAXIAL_STAGE, 30, 0.8, -50.0);
        tension.e_macro = -0.01;
        let mut deeper = record(UNIAXIAL_STAGE, 40, 0.7, -80.0);
        deeper.e_macro = -0.02;
        let curve = Curve {
            records: vec![
                record("isotropic", 10, 1.0, 100.0),
                record(UNIAXIAL_STAGE, 20, 0.9, 200.0),
                tension,
                deeper,
            ],
        };
        let warnings = curve.meaningless_record_warnings();
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(
            warnings[0].starts_with("stage `uniaxial`: 2 of 3 records have e_M < 0")
                && warnings[0].contains("lowest -2.000e-2, first at step 30"),
            "{}",
            warnings[0]
        );
        assert!(
            warnings[1].starts_with("stage `uniaxial`: 2 of 3 records have σ_zz [Pa] < 0")
                && warnings[1].contains("lowest -8.000e1, first at step 30"),
            "{}",
            warnings[1]
        );
        let sound = Curve {
            records: vec![record(UNIAXIAL_STAGE, 20, 0.9, 0.0)],
        };
        assert!(sound.meaningless_record_warnings().is_empty());
    }

    #[test]
    fn void_ratio_is_interpolated_inside_the_stage_only() {
        let curve = Curve {
            records: vec![
                record("compaction", 1, 0.5, 150.0),
                record(UNIAXIAL_STAGE, 2, 1.0, 100.0),
                record(UNIAXIAL_STAGE, 3, 0.8, 300.0),
            ],
        };
        let e = curve.void_ratio_at_sigma_zz(UNIAXIAL_STAGE, 150.0).unwrap();
        assert!((e - 0.95).abs() < 1e-12);
        assert_eq!(curve.void_ratio_at_sigma_zz(UNIAXIAL_STAGE, 400.0), None);
    }

    #[test]
    fn stress_near_a_void_ratio_is_the_mean_of_the_stage_samples_there() {
        let curve = Curve {
            records: vec![
                record("isotropic", 1, 0.96, 9.0),
                record("uniaxial", 2, 1.00, 1.0),
                record("uniaxial", 3, 0.97, 2.0),
                record("uniaxial", 4, 0.95, 3.0),
                record("uniaxial", 5, 0.90, 4.0),
            ],
        };
        let near = curve.mean_sigma_zz_near_void_ratio("uniaxial", 0.96, 0.02);
        assert_eq!(near, Some(2.5));
        assert_eq!(
            curve.mean_sigma_zz_near_void_ratio("uniaxial", 0.5, 0.02),
            None
        );
    }

    #[test]
    fn csv_without_the_delta0_column_reads_with_delta0_zero() {
        let curve = Curve {
            records: vec![record(UNIAXIAL_STAGE, 20, 0.9, 200.0)],
        };
        let mut bytes = Vec::new();
        curve.write_csv(&mut bytes).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        // Drop the last column, as written before `delta0` existed.
        let old: String = text
            .lines()
            .map(|line| format!("{}\n", &line[..line.rfind(',').unwrap()]))
            .collect();
        assert!(old.lines().next().unwrap().ends_with(",coordination"));
        let back = Curve::read_csv(old.as_bytes()).unwrap();
        assert_eq!(back.records[0].delta0, 0.0);
        assert_eq!(back.records[0].e, 0.9);
    }
}
