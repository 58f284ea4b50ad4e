//! The discovery file: a campaign file (`[model]`, `[[parameters]]`, `[fixed]`,
//! `[target]` or `[[targets]]`, `[filter]`, `[local]`, every key as `smectite calibrate`
//! reads it) plus a `[discover]` table. Documented key by key in `config/README.md`.

use super::models::DiscoverModel;
use crate::campaign::file::{Local, Parts, check_model, parse_parts};
use anyhow::Context;
use serde::Deserialize;
use smectite_api::{CreateDiscovery, DiscoverSpec, ModelSpec};
use smectite_coordinator::discovery::plan::Plan;
use std::path::Path;

/// A parsed, checked discovery file.
#[derive(Debug, Clone)]
pub struct DiscoverFile {
    /// The campaign's name (the default output folder).
    pub name: String,
    /// The model table.
    pub model: DiscoverModel,
    /// The checked discovery (the same checks as the coordinator's).
    pub plan: Plan,
    /// Local execution settings.
    pub local: Local,
    /// The file as the coordinator takes it (`smectite discover --coordinator`).
    pub request: CreateDiscovery,
}

/// Only the model kind, to choose how the rest of the file is read.
#[derive(Deserialize)]
struct Probe {
    model: ProbeModel,
}

#[derive(Deserialize)]
struct ProbeModel {
    kind: String,
}

/// The analytic test-bed's model table.
#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum AnalyticTable {
    Analytic {
        /// Wall time added to each run, milliseconds.
        #[serde(default)]
        delay_ms: u64,
    },
}

impl DiscoverFile {
    /// Reads and checks `path`.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the discovery file {}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, dir).with_context(|| format!("in the discovery file {}", path.display()))
    }

    /// Parses and checks a discovery file's text; relative paths in it are
    /// read from `dir`.
    pub fn parse(text: &str, dir: &Path) -> anyhow::Result<Self> {
        let analytic = toml::from_str::<Probe>(text)
            .is_ok_and(|p| p.model.kind == smectite_discover::candidate::ANALYTIC);
        let parts: Parts<DiscoverModel, DiscoverSpec> = if analytic {
            parse_parts::<AnalyticTable, DiscoverSpec>(text, dir)?.map_model(
                |AnalyticTable::Analytic { delay_ms }| DiscoverModel::Analytic { delay_ms },
            )
        } else {
            let p: Parts<ModelSpec, DiscoverSpec> = parse_parts(text, dir)?;
            check_model(&p.model)?;
            p.map_model(DiscoverModel::Campaign)
        };
        let model = parts.model.clone();
        let request = CreateDiscovery {
            name: parts.name.clone(),
            model: model.spec(),
            parameters: parts.parameters,
            fixed: parts.fixed,
            target: parts.target,
            targets: parts.targets,
            filter: parts.filter,
            seed: parts.seed,
            discover: parts.discover,
        };
        let plan = Plan::new(&request).map_err(anyhow::Error::msg)?;
        Ok(Self {
            name: parts.name,
            model,
            plan,
            local: parts.local,
            request,
        })
    }
}
