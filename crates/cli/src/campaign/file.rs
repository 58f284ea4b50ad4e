//! The campaign file (TOML): what to submit to a coordinator, and how many
//! local workers `smectite calibrate` starts. Documented key by key in
//! `config/README.md`.

use super::target_file::TargetFile;
use anyhow::{Context, bail};
use serde::Deserialize;
use smectite_api::{CreateCampaign, FilterSpec, ModelSpec, ParameterSpec, TargetSpec};
use std::collections::BTreeMap;
use std::path::Path;

/// The default campaign, embedded so that it runs from any directory.
pub const DEFAULT_CAMPAIGN: &str = include_str!("../../../../config/febex-water.toml");
/// The name under which the embedded default is reported.
pub const DEFAULT_CAMPAIGN_NAME: &str = "config/febex-water.toml (embedded)";

/// A parsed, checked campaign file.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignFile {
    /// The submission.
    pub spec: CreateCampaign,
    /// Local execution settings.
    pub local: Local,
}

/// How `smectite calibrate` runs the jobs on this machine.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Local {
    /// Jobs run at once [default: cores / threads_per_job].
    pub workers: Option<usize>,
    /// Engine threads per job.
    #[serde(default = "one")]
    pub threads_per_job: usize,
}

fn one() -> usize {
    1
}

impl Default for Local {
    fn default() -> Self {
        Self {
            workers: None,
            threads_per_job: 1,
        }
    }
}

/// The observed curve as written inline in the file: stresses in kPa, or for
/// another observable path (`model.observable`) `x` and `y` in its units;
/// each with optional standard deviations `y_err`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Target {
    #[serde(default)]
    stress_kpa: Vec<f64>,
    #[serde(default)]
    void_ratio: Vec<f64>,
    #[serde(default)]
    x: Vec<f64>,
    #[serde(default)]
    y: Vec<f64>,
    #[serde(default)]
    y_err: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: String,
    seed: u64,
    #[serde(default)]
    lease_seconds: Option<f64>,
    #[serde(default)]
    max_attempts: Option<u32>,
    model: ModelSpec,
    parameters: Vec<ParameterSpec>,
    #[serde(default)]
    fixed: BTreeMap<String, f64>,
    /// Inline numbers or a CSV file (`file`), told apart by the key `file`.
    target: toml::Table,
    #[serde(default)]
    filter: FilterSpec,
    #[serde(default)]
    local: Local,
}

impl CampaignFile {
    /// Reads `path`, or the embedded default when `None`.
    pub fn load(path: Option<&Path>) -> anyhow::Result<Self> {
        match path {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading the campaign file {}", p.display()))?;
                Self::parse(&text, p.parent())
                    .with_context(|| format!("in the campaign file {}", p.display()))
            }
            None => Self::parse(DEFAULT_CAMPAIGN, None).context(DEFAULT_CAMPAIGN_NAME),
        }
    }

    /// Parses and checks a campaign file's text; a target file's relative
    /// path is read from `folder` (the campaign file's).
    pub fn parse(text: &str, folder: Option<&Path>) -> anyhow::Result<Self> {
        let raw: Raw = toml::from_str(text)?;
        let target = if raw.target.contains_key("file") {
            let spec: TargetFile = raw.target.try_into().context("[target]")?;
            spec.read(folder)?
        } else {
            inline_target(raw.target.try_into().context("[target]")?)?
        };
        if let Some(n) = raw.local.workers.filter(|n| *n == 0) {
            bail!("local.workers = {n}: expected at least 1 (or leave it out for one per core)");
        }
        if raw.local.threads_per_job == 0 {
            bail!("local.threads_per_job = 0: expected at least 1");
        }
        if let ModelSpec::DemOedometer {
            clusters,
            particles_per_cluster,
            strain_rate_scale,
            ..
        } = &raw.model
        {
            if *clusters == 0 || *particles_per_cluster == 0 {
                bail!("model.clusters and model.particles_per_cluster: expected at least 1 each");
            }
            if !(strain_rate_scale.is_finite() && *strain_rate_scale > 0.0) {
                bail!("model.strain_rate_scale = {strain_rate_scale}: expected a positive factor");
            }
        }
        let mut spec = CreateCampaign {
            name: raw.name,
            model: raw.model,
            parameters: raw.parameters,
            fixed: raw.fixed,
            target,
            filter: raw.filter,
            seed: raw.seed,
            // The API's own defaults, taken from a minimal submission.
            ..serde_json::from_value(serde_json::json!({
                "name": "", "model": {"kind": "synthetic"}, "parameters": [],
                "target": {"x": [], "y": []}, "seed": 0
            }))?
        };
        if let Some(v) = raw.lease_seconds {
            spec.lease_seconds = v;
        }
        if let Some(v) = raw.max_attempts {
            spec.max_attempts = v;
        }
        Ok(Self {
            spec,
            local: raw.local,
        })
    }
}

/// The inline target, checked and in the API's units (stresses in Pa).
fn inline_target(t: Target) -> anyhow::Result<TargetSpec> {
    // The coordinator checks x (positive, increasing) and names `target.x`.
    let general = !(t.x.is_empty() && t.y.is_empty());
    if general && !(t.stress_kpa.is_empty() && t.void_ratio.is_empty()) {
        bail!("target: expected either stress_kpa and void_ratio, or x and y, not both");
    }
    if t.x.len() != t.y.len() {
        bail!(
            "target: x has {} values and y {}; expected one y per x",
            t.x.len(),
            t.y.len()
        );
    }
    if t.stress_kpa.len() != t.void_ratio.len() {
        bail!(
            "target: stress_kpa has {} values and void_ratio {}; expected one void ratio per stress",
            t.stress_kpa.len(),
            t.void_ratio.len()
        );
    }
    if let Some(i) = t
        .stress_kpa
        .iter()
        .position(|s| !(s.is_finite() && *s > 0.0))
    {
        bail!(
            "target.stress_kpa[{i}] = {}: expected a positive stress in kPa",
            t.stress_kpa[i]
        );
    }
    if t.stress_kpa.windows(2).any(|w| w[1] <= w[0]) {
        bail!("target.stress_kpa: expected strictly increasing stresses");
    }
    let (x, y) = if general {
        (t.x, t.y)
    } else {
        (t.stress_kpa.iter().map(|s| s * 1e3).collect(), t.void_ratio)
    };
    if let Some(err) = &t.y_err
        && err.len() != y.len()
    {
        bail!(
            "target.y_err: {} values for {} points; expected one standard deviation per point",
            err.len(),
            y.len()
        );
    }
    Ok(TargetSpec {
        x,
        y,
        y_err: t.y_err,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_default_parses_to_a_dem_campaign_on_the_febex_data() {
        let c = CampaignFile::load(None).unwrap();
        assert!(matches!(c.spec.model, ModelSpec::DemOedometer { .. }));
        // Thesis table 4.1, distilled water: 500/1000/2000 kPa → 0.96/0.93/0.85.
        assert_eq!(c.spec.target.x, vec![5e5, 1e6, 2e6]);
        assert_eq!(c.spec.target.y, vec![0.96, 0.93, 0.85]);
    }

    #[test]
    fn the_chemical_campaign_targets_a_strain_time_path_as_given() {
        let text = include_str!("../../../../config/chemical-dw-sa.toml");
        let c = CampaignFile::parse(text, None).unwrap();
        let ModelSpec::DemOedometer { observable, .. } = &c.spec.model else {
            panic!("not a DEM campaign")
        };
        assert_eq!(observable.stages, vec!["chemical".to_string()]);
        assert_eq!(c.spec.target.x.len(), 6);
        assert_eq!(c.spec.target.x[0], 2.32e-5);
        let both = text.replace(
            "[target]",
            "[target]\nstress_kpa = [1.0]\nvoid_ratio = [1.0]",
        );
        let err = format!("{:#}", CampaignFile::parse(&both, None).unwrap_err());
        assert!(err.contains("target") && err.contains("not both"), "{err}");
    }

    #[test]
    fn errors_name_the_field() {
        let base = CampaignFile::load(None).unwrap();
        assert!(base.spec.parameters.len() >= 2);
        let bad = DEFAULT_CAMPAIGN.replace(
            "stress_kpa = [500.0, 1000.0, 2000.0]",
            "stress_kpa = [500.0, 1000.0]",
        );
        let err = format!("{:#}", CampaignFile::parse(&bad, None).unwrap_err());
        assert!(
            err.contains("stress_kpa") && err.contains("void_ratio"),
            "{err}"
        );
        let unknown = format!("{DEFAULT_CAMPAIGN}\n[extra]\nx = 1\n");
        let err = format!("{:#}", CampaignFile::parse(&unknown, None).unwrap_err());
        assert!(err.contains("extra"), "{err}");
        let workers = DEFAULT_CAMPAIGN.replace("[local]", "[local]\nworkers = 0");
        let err = format!("{:#}", CampaignFile::parse(&workers, None).unwrap_err());
        assert!(err.contains("local.workers"), "{err}");
    }

    #[test]
    fn a_target_file_beside_the_campaign_file_is_embedded_in_the_submission() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("data")).unwrap();
        std::fs::write(
            dir.path().join("data/febex.csv"),
            "sigma_v_kpa,e,e_sd\n500,0.96,0.01\n1000,0.93,0.01\n2000,0.85,0.02\n",
        )
        .unwrap();
        let start = DEFAULT_CAMPAIGN.find("[target]").unwrap();
        let end = start + DEFAULT_CAMPAIGN[start..].find("\n[").unwrap();
        let text = format!(
            "{}[target]\nfile = \"data/febex.csv\"\nx_column = \"sigma_v_kpa\"\ny_column = \"e\"\ny_err_column = \"e_sd\"\nx_factor = 1000.0\n{}",
            &DEFAULT_CAMPAIGN[..start],
            &DEFAULT_CAMPAIGN[end..]
        );
        let path = dir.path().join("campaign.toml");
        std::fs::write(&path, &text).unwrap();
        let c = CampaignFile::load(Some(&path)).unwrap();
        let inline = CampaignFile::load(None).unwrap();
        // The same three points as the embedded default's, in Pa, with their uncertainties.
        assert_eq!(c.spec.target.x, inline.spec.target.x);
        assert_eq!(c.spec.target.y, inline.spec.target.y);
        assert_eq!(c.spec.target.y_err, Some(vec![0.01, 0.01, 0.02]));
        let json = serde_json::to_string(&c.spec).unwrap();
        assert!(!json.contains("febex.csv"), "the path stays here: {json}");
        // A key of neither form is refused by name.
        let typo = text.replace("x_factor", "x_scale");
        std::fs::write(&path, typo).unwrap();
        let err = format!("{:#}", CampaignFile::load(Some(&path)).unwrap_err());
        assert!(err.contains("x_scale") && err.contains("[target]"), "{err}");
    }

    #[test]
    fn inline_uncertainties_need_one_per_point() {
        let text = DEFAULT_CAMPAIGN.replace(
            "void_ratio = [0.96, 0.93, 0.85]",
            "void_ratio = [0.96, 0.93, 0.85]\ny_err = [0.01, 0.02]",
        );
        assert_ne!(text, DEFAULT_CAMPAIGN);
        let err = format!("{:#}", CampaignFile::parse(&text, None).unwrap_err());
        assert!(
            err.contains("target.y_err") && err.contains("2 values for 3"),
            "{err}"
        );
        let ok = text.replace("[0.01, 0.02]", "[0.01, 0.02, 0.03]");
        let c = CampaignFile::parse(&ok, None).unwrap();
        assert_eq!(c.spec.target.y_err, Some(vec![0.01, 0.02, 0.03]));
    }
}
