//! Everything the report needs, read from a campaign database.

use anyhow::{Context, bail};
use smectite_api::{Curve, SampleRecord};
use smectite_calib::PosteriorSummary;
use smectite_store::{CampaignRow, IterationRow, Store};
use std::collections::BTreeMap;

/// One iteration: its row, its samples and the posterior after it.
#[derive(Debug, Clone)]
pub struct Iteration {
    /// The stored row.
    pub row: IterationRow,
    /// Its parameter sets, in index order.
    pub samples: Vec<SampleRecord>,
    /// The filter's posterior after it, once it closed.
    pub posterior: Option<PosteriorSummary>,
}

/// A campaign as stored.
#[derive(Debug, Clone)]
pub struct CampaignData {
    /// The campaign.
    pub campaign: CampaignRow,
    /// Its iterations in order.
    pub iterations: Vec<Iteration>,
    /// The accepted curve of every finished job, by job id.
    pub curves: BTreeMap<i64, Curve>,
}

impl CampaignData {
    /// Reads campaign `id` (or the only campaign when `None`).
    pub async fn load(store: &Store, id: Option<i64>) -> anyhow::Result<Self> {
        let campaigns = store.campaigns().await?;
        let campaign = match id {
            Some(id) => campaigns
                .into_iter()
                .find(|c| c.id == id)
                .with_context(|| format!("no campaign {id}"))?,
            None if campaigns.len() == 1 => campaigns.into_iter().next().expect("one campaign"),
            None if campaigns.is_empty() => bail!("the database holds no campaign"),
            None => {
                let listed: Vec<String> = campaigns
                    .iter()
                    .map(|c| format!("  {} `{}` ({})", c.id, c.spec.name, c.status.as_str()))
                    .collect();
                bail!(
                    "the database holds {} campaigns; name one with --campaign ID:\n{}",
                    campaigns.len(),
                    listed.join("\n")
                )
            }
        };
        let mut iterations = Vec::new();
        let mut curves = BTreeMap::new();
        for row in store.iterations(campaign.id).await? {
            let samples = store.samples(campaign.id, row.iteration).await?;
            for s in samples.iter().filter(|s| s.state == "done") {
                if let Some(c) = store.curve(s.job_id).await? {
                    curves.insert(s.job_id, c);
                }
            }
            let posterior = row
                .posterior_json
                .as_deref()
                .map(serde_json::from_str::<PosteriorSummary>)
                .transpose()
                .with_context(|| format!("the stored posterior of iteration {}", row.iteration))?;
            iterations.push(Iteration {
                row,
                samples,
                posterior,
            });
        }
        Ok(Self {
            campaign,
            iterations,
            curves,
        })
    }

    /// Every sample in the filter's order (iteration by iteration, by index),
    /// the order in which posterior weights are listed.
    pub fn all_samples(&self) -> Vec<&SampleRecord> {
        self.iterations.iter().flat_map(|it| &it.samples).collect()
    }

    /// The last posterior.
    pub fn posterior(&self) -> Option<&PosteriorSummary> {
        self.iterations
            .iter()
            .rev()
            .find_map(|it| it.posterior.as_ref())
    }

    /// The campaign as seen by target `k` alone: its jobs (one per parameter
    /// set, so samples and weights stay aligned), its curve as the single
    /// `target` and its model; the campaign itself for a single target.
    pub fn target_view(&self, k: usize) -> Self {
        let spec = &self.campaign.spec;
        let n = spec.target_count() as i64;
        if n == 1 {
            return self.clone();
        }
        let mut view = self.clone();
        let s = &mut view.campaign.spec;
        s.model = spec.model_for(k).unwrap_or_else(|_| spec.model.clone());
        s.target = Some(spec.target_list()[k].curve());
        s.targets.clear();
        for it in &mut view.iterations {
            it.samples.retain(|r| r.index % n == k as i64);
        }
        view
    }

    /// Weights of `iteration`'s own samples in the posterior after it.
    pub fn iteration_weights(&self, iteration: usize) -> Option<Vec<f64>> {
        let offset: usize = self.iterations[..iteration]
            .iter()
            .map(|it| it.samples.len())
            .sum();
        let it = &self.iterations[iteration];
        let w = &it.posterior.as_ref()?.weights;
        Some(
            (0..it.samples.len())
                .map(|i| w.get(offset + i).copied().unwrap_or(0.0))
                .collect(),
        )
    }
}
