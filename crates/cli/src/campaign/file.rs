//! The campaign file (TOML): what to submit to a coordinator, and how many
//! local workers `smectite calibrate` starts. Documented key by key in
//! `config/README.md`.

use super::target_file::TargetFile;
use anyhow::{Context, bail};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use smectite_api::{CreateCampaign, FilterSpec, ModelSpec, NamedTarget, ParameterSpec, TargetSpec};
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
struct Raw<M, D> {
    name: String,
    seed: u64,
    #[serde(default)]
    lease_seconds: Option<f64>,
    #[serde(default)]
    max_attempts: Option<u32>,
    model: M,
    parameters: Vec<ParameterSpec>,
    #[serde(default)]
    fixed: BTreeMap<String, f64>,
    /// Inline numbers or a CSV file (`file`), told apart by the key `file`.
    #[serde(default)]
    target: Option<toml::Table>,
    /// `[[targets]]`: each a name, its data as `[target]`'s, and `model`.
    #[serde(default)]
    targets: Vec<toml::Table>,
    #[serde(default)]
    filter: FilterSpec,
    #[serde(default)]
    local: Local,
    #[serde(default)]
    discover: D,
}

/// A campaign file's keys, checked, over any model table `M` and `[discover]` table `D`
/// (`smectite discover` reads the same file with its own table and model kinds).
#[derive(Debug, Clone, PartialEq)]
pub struct Parts<M, D> {
    /// `name`.
    pub name: String,
    /// `seed`.
    pub seed: u64,
    /// `lease_seconds`, if given.
    pub lease_seconds: Option<f64>,
    /// `max_attempts`, if given.
    pub max_attempts: Option<u32>,
    /// `[model]`.
    pub model: M,
    /// `[[parameters]]`.
    pub parameters: Vec<ParameterSpec>,
    /// `[fixed]`.
    pub fixed: BTreeMap<String, f64>,
    /// `[target]`, stresses in Pa (or `None` with `[[targets]]`).
    pub target: Option<TargetSpec>,
    /// `[[targets]]`, stresses in Pa.
    pub targets: Vec<NamedTarget>,
    /// `[filter]`.
    pub filter: FilterSpec,
    /// `[local]`.
    pub local: Local,
    /// `[discover]`.
    pub discover: D,
}

impl<M, D> Parts<M, D> {
    /// The same parts with the model table replaced by `f` of it.
    pub fn map_model<N>(self, f: impl FnOnce(M) -> N) -> Parts<N, D> {
        Parts {
            name: self.name,
            seed: self.seed,
            lease_seconds: self.lease_seconds,
            max_attempts: self.max_attempts,
            model: f(self.model),
            parameters: self.parameters,
            fixed: self.fixed,
            target: self.target,
            targets: self.targets,
            filter: self.filter,
            local: self.local,
            discover: self.discover,
        }
    }
}

/// Parses a campaign file's text with model table `M` and `[discover]` table `D`, and
/// checks the target and the local settings. Unknown keys are refused with their line
/// and column. A model's `data_file` (relative to `dir`) is read into its `data`.
pub fn parse_parts<M: DeserializeOwned, D: DeserializeOwned + Default>(
    text: &str,
    dir: &Path,
) -> anyhow::Result<Parts<M, D>> {
    let raw: Raw<M, D> = match with_data_inlined(text, dir)? {
        // Through a table: the inlined text has no line numbers of its own.
        Some(table) => table.try_into()?,
        None => toml::from_str(text)?,
    };
    let (target, targets) = match (raw.target, raw.targets.is_empty()) {
        (Some(_), false) => {
            bail!("targets: given beside [target]; expected one [target] or several [[targets]]")
        }
        (None, true) => bail!("target: missing; expected a [target] table or [[targets]] tables"),
        (Some(t), true) => (Some(target_data(t, "target", dir)?), vec![]),
        (None, false) => (
            None,
            raw.targets
                .into_iter()
                .enumerate()
                .map(|(i, t)| named_target(t, i, dir))
                .collect::<anyhow::Result<_>>()?,
        ),
    };
    if let Some(n) = raw.local.workers.filter(|n| *n == 0) {
        bail!("local.workers = {n}: expected at least 1 (or leave it out for one per core)");
    }
    if raw.local.threads_per_job == 0 {
        bail!("local.threads_per_job = 0: expected at least 1");
    }
    Ok(Parts {
        name: raw.name,
        seed: raw.seed,
        lease_seconds: raw.lease_seconds,
        max_attempts: raw.max_attempts,
        model: raw.model,
        parameters: raw.parameters,
        fixed: raw.fixed,
        target,
        targets,
        filter: raw.filter,
        local: raw.local,
        discover: raw.discover,
    })
}

/// The checks of a campaign model table the API's schema leaves to the file.
pub fn check_model(model: &ModelSpec) -> anyhow::Result<()> {
    if let ModelSpec::DemOedometer {
        clusters,
        particles_per_cluster,
        strain_rate_scale,
        ..
    } = model
    {
        if *clusters == 0 || *particles_per_cluster == 0 {
            bail!("model.clusters and model.particles_per_cluster: expected at least 1 each");
        }
        if !(strain_rate_scale.is_finite() && *strain_rate_scale > 0.0) {
            bail!("model.strain_rate_scale = {strain_rate_scale}: expected a positive factor");
        }
    }
    Ok(())
}

impl CampaignFile {
    /// Reads `path`, or the embedded default when `None`.
    pub fn load(path: Option<&Path>) -> anyhow::Result<Self> {
        match path {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("reading the campaign file {}", p.display()))?;
                Self::parse(&text, p.parent().unwrap_or(Path::new(".")))
                    .with_context(|| format!("in the campaign file {}", p.display()))
            }
            None => Self::parse(DEFAULT_CAMPAIGN, Path::new(".")).context(DEFAULT_CAMPAIGN_NAME),
        }
    }

    /// Parses and checks a campaign file's text. Relative paths in it (a
    /// `spheres` model's `data_file`, a `target.file`) are read from `dir`
    /// into the submission, which carries them so that any worker can run
    /// it. A `[discover]` table is `smectite discover`'s and is not read
    /// here: the file calibrates its base model.
    pub fn parse(text: &str, dir: &Path) -> anyhow::Result<Self> {
        let raw: Parts<ModelSpec, Option<toml::Value>> = parse_parts(text, dir)?;
        check_model(&raw.model)?;
        let mut spec = CreateCampaign {
            name: raw.name,
            model: raw.model,
            parameters: raw.parameters,
            fixed: raw.fixed,
            target: raw.target,
            targets: raw.targets,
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

/// The file as a table with its model's `data_file = "PATH"` replaced by
/// `data = "<its text>"`, or `None` when the model names no data file.
fn with_data_inlined(text: &str, dir: &Path) -> anyhow::Result<Option<toml::Table>> {
    let mut table: toml::Table = toml::from_str(text)?;
    let Some(toml::Value::Table(model)) = table.get_mut("model") else {
        return Ok(None);
    };
    let Some(file) = model.remove("data_file") else {
        return Ok(None);
    };
    let Some(file) = file.as_str() else {
        bail!("model.data_file: expected the path of a LAMMPS data file, as a string");
    };
    if model.contains_key("data") {
        bail!("model: expected either data_file or data, not both");
    }
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("model.data_file: reading {}", path.display()))?;
    model.insert("data".into(), toml::Value::String(text));
    Ok(Some(table))
}

/// A `[target]` table (or a `[[targets]]` one less its own keys): inline
/// numbers or a CSV file, told apart by the key `file`; `field` names it in errors.
fn target_data(table: toml::Table, field: &str, dir: &Path) -> anyhow::Result<TargetSpec> {
    let t = if table.contains_key("file") {
        let spec: TargetFile = table.try_into().with_context(|| format!("[{field}]"))?;
        spec.read(Some(dir))
    } else {
        inline_target(table.try_into().with_context(|| format!("[{field}]"))?)
    };
    t.with_context(|| field.to_string())
}

/// `[[targets]]` number `i`: its `name` and `model` keys, the rest its data.
fn named_target(mut table: toml::Table, i: usize, dir: &Path) -> anyhow::Result<NamedTarget> {
    let field = format!("targets[{i}]");
    let name = match table.remove("name") {
        Some(toml::Value::String(n)) => n,
        Some(v) => bail!("{field}.name = {v}: expected a string"),
        None => bail!("{field}.name: missing; expected a name for this target"),
    };
    let model = match table.remove("model") {
        Some(toml::Value::Table(m)) => Some(
            serde_json::to_value(m)?
                .as_object()
                .cloned()
                .context("a table")?,
        ),
        Some(v) => bail!("{field}.model = {v}: expected a table of model keys"),
        None => None,
    };
    let data = target_data(table, &field, dir)?;
    Ok(NamedTarget {
        name,
        x: data.x,
        y: data.y,
        y_err: data.y_err,
        model,
    })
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
        assert_eq!(c.spec.target.as_ref().unwrap().x, vec![5e5, 1e6, 2e6]);
        assert_eq!(c.spec.target.as_ref().unwrap().y, vec![0.96, 0.93, 0.85]);
    }

    #[test]
    fn the_chemical_campaign_targets_a_strain_time_path_as_given() {
        let text = include_str!("../../../../config/chemical-dw-sa.toml");
        let c = CampaignFile::parse(text, Path::new(".")).unwrap();
        let ModelSpec::DemOedometer { observable, .. } = &c.spec.model else {
            panic!("not a DEM campaign")
        };
        assert_eq!(observable.stages, vec!["chemical".to_string()]);
        assert_eq!(c.spec.target.as_ref().unwrap().x.len(), 6);
        assert_eq!(c.spec.target.as_ref().unwrap().x[0], 2.32e-5);
        let both = text.replace(
            "[target]",
            "[target]\nstress_kpa = [1.0]\nvoid_ratio = [1.0]",
        );
        let err = format!(
            "{:#}",
            CampaignFile::parse(&both, Path::new(".")).unwrap_err()
        );
        assert!(err.contains("target") && err.contains("not both"), "{err}");
    }

    #[test]
    fn the_spheres_campaign_carries_its_data_file_read_from_beside_it() {
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config");
        let c = CampaignFile::load(Some(&config.join("spheres-campaign.toml"))).unwrap();
        let ModelSpec::Spheres {
            data, observable, ..
        } = &c.spec.model
        else {
            panic!("not a spheres campaign")
        };
        let gas = std::fs::read_to_string(config.join("data/gas_N200.data")).unwrap();
        assert_eq!(data, &gas);
        assert_eq!(observable.stages, vec!["oedometric".to_string()]);
        let text = std::fs::read_to_string(config.join("spheres-campaign.toml")).unwrap();
        // Relative to the file's folder, not the working directory.
        let err = format!(
            "{:#}",
            CampaignFile::parse(&text, Path::new(".")).unwrap_err()
        );
        assert!(err.contains("model.data_file"), "{err}");
        let both = text.replace("timeout_s = 600", "timeout_s = 600\ndata = \"x\"");
        let err = format!("{:#}", CampaignFile::parse(&both, &config).unwrap_err());
        assert!(err.contains("data_file or data"), "{err}");
    }

    #[test]
    fn errors_name_the_field() {
        let base = CampaignFile::load(None).unwrap();
        assert!(base.spec.parameters.len() >= 2);
        let bad = DEFAULT_CAMPAIGN.replace(
            "stress_kpa = [500.0, 1000.0, 2000.0]",
            "stress_kpa = [500.0, 1000.0]",
        );
        let err = format!(
            "{:#}",
            CampaignFile::parse(&bad, Path::new(".")).unwrap_err()
        );
        assert!(
            err.contains("stress_kpa") && err.contains("void_ratio"),
            "{err}"
        );
        let unknown = format!("{DEFAULT_CAMPAIGN}\n[extra]\nx = 1\n");
        let err = format!(
            "{:#}",
            CampaignFile::parse(&unknown, Path::new(".")).unwrap_err()
        );
        assert!(err.contains("extra"), "{err}");
        let workers = DEFAULT_CAMPAIGN.replace("[local]", "[local]\nworkers = 0");
        let err = format!(
            "{:#}",
            CampaignFile::parse(&workers, Path::new(".")).unwrap_err()
        );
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
        assert_eq!(
            c.spec.target.as_ref().unwrap().x,
            inline.spec.target.as_ref().unwrap().x
        );
        assert_eq!(
            c.spec.target.as_ref().unwrap().y,
            inline.spec.target.as_ref().unwrap().y
        );
        assert_eq!(
            c.spec.target.as_ref().unwrap().y_err,
            Some(vec![0.01, 0.01, 0.02])
        );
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
        let err = format!(
            "{:#}",
            CampaignFile::parse(&text, Path::new(".")).unwrap_err()
        );
        assert!(
            err.contains("target.y_err") && err.contains("2 values for 3"),
            "{err}"
        );
        let ok = text.replace("[0.01, 0.02]", "[0.01, 0.02, 0.03]");
        let c = CampaignFile::parse(&ok, Path::new(".")).unwrap();
        assert_eq!(
            c.spec.target.as_ref().unwrap().y_err,
            Some(vec![0.01, 0.02, 0.03])
        );
    }
}
