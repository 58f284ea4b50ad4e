//! A user-scope client of a coordinator's `/api/v1`: submit, inspect, read.

use anyhow::{Context, bail};
use serde::de::DeserializeOwned;
use smectite_api::{
    API_PREFIX, CampaignView, CreateCampaign, CreateDiscovery, Curve, DiscoveryReportView,
    DiscoveryView, ErrorBody, ExtendCampaign, IterationView, PosteriorView, SampleView,
};
use std::path::Path;

/// A coordinator and the token to talk to it.
#[derive(Debug, Clone)]
pub struct Client {
    http: reqwest::Client,
    base: String,
    token: String,
}

impl Client {
    /// A client of `base` (e.g. `https://login2:8443`) with a user-scope
    /// token, also trusting the CA in `ca_cert` if given.
    pub fn new(base: &str, token: &str, ca_cert: Option<&Path>) -> anyhow::Result<Self> {
        let mut builder = reqwest::Client::builder().timeout(std::time::Duration::from_secs(60));
        if let Some(path) = ca_cert {
            builder = smectite_worker::trust_ca_file(builder, path).context("--ca-cert")?;
        }
        let http = builder.build().context("building the HTTP client")?;
        Ok(Self {
            http,
            base: base.trim_end_matches('/').to_string(),
            token: token.to_string(),
        })
    }

    async fn send<T: DeserializeOwned>(
        &self,
        request: reqwest::RequestBuilder,
        what: &str,
    ) -> anyhow::Result<T> {
        let response = request
            .bearer_auth(&self.token)
            .send()
            .await
            .with_context(|| format!("{what}: the coordinator at {} did not answer", self.base))?;
        let status = response.status();
        if !status.is_success() {
            let text = response.text().await.unwrap_or_default();
            let message = serde_json::from_str::<ErrorBody>(&text)
                .map(|b| b.error)
                .unwrap_or(text);
            bail!("{what}: the coordinator answered {status}: {message}");
        }
        response
            .json()
            .await
            .with_context(|| format!("{what}: unreadable reply"))
    }

    fn url(&self, path: &str) -> String {
        format!("{}{API_PREFIX}{path}", self.base)
    }

    /// Submits a campaign.
    pub async fn submit(&self, spec: &CreateCampaign) -> anyhow::Result<CampaignView> {
        self.send(
            self.http.post(self.url("/campaigns")).json(spec),
            "submitting the campaign",
        )
        .await
    }

    /// Submits a discovery.
    pub async fn submit_discovery(&self, spec: &CreateDiscovery) -> anyhow::Result<DiscoveryView> {
        self.send(
            self.http.post(self.url("/discoveries")).json(spec),
            "submitting the discovery",
        )
        .await
    }

    /// One discovery.
    pub async fn discovery(&self, id: i64) -> anyhow::Result<DiscoveryView> {
        self.send(
            self.http.get(self.url(&format!("/discoveries/{id}"))),
            &format!("reading discovery {id}"),
        )
        .await
    }

    /// A finished discovery's report.
    pub async fn discovery_report(&self, id: i64) -> anyhow::Result<DiscoveryReportView> {
        self.send(
            self.http
                .get(self.url(&format!("/discoveries/{id}/report"))),
            &format!("reading the report of discovery {id}"),
        )
        .await
    }

    /// Every campaign.
    pub async fn campaigns(&self) -> anyhow::Result<Vec<CampaignView>> {
        self.send(self.http.get(self.url("/campaigns")), "listing campaigns")
            .await
    }

    /// One campaign.
    pub async fn campaign(&self, id: i64) -> anyhow::Result<CampaignView> {
        self.send(
            self.http.get(self.url(&format!("/campaigns/{id}"))),
            &format!("reading campaign {id}"),
        )
        .await
    }

    /// Continues a cancelled campaign.
    pub async fn resume(&self, id: i64) -> anyhow::Result<CampaignView> {
        self.send(
            self.http.post(self.url(&format!("/campaigns/{id}/resume"))),
            &format!("resuming campaign {id}"),
        )
        .await
    }

    /// Stops handing out a campaign's jobs.
    pub async fn cancel(&self, id: i64) -> anyhow::Result<CampaignView> {
        self.send(
            self.http.post(self.url(&format!("/campaigns/{id}/cancel"))),
            &format!("cancelling campaign {id}"),
        )
        .await
    }

    /// Adds `iterations` to a converged or finished campaign.
    pub async fn extend(&self, id: i64, iterations: u32) -> anyhow::Result<CampaignView> {
        self.send(
            self.http
                .post(self.url(&format!("/campaigns/{id}/extend")))
                .json(&ExtendCampaign { iterations }),
            &format!("extending campaign {id}"),
        )
        .await
    }

    /// The parameter sets of one iteration with their weights.
    pub async fn samples(&self, id: i64, iteration: i64) -> anyhow::Result<Vec<SampleView>> {
        self.send(
            self.http
                .get(self.url(&format!("/campaigns/{id}/iterations/{iteration}/samples"))),
            &format!("reading the samples of campaign {id}, iteration {iteration}"),
        )
        .await
    }

    /// The accepted curve of a job.
    pub async fn curve(&self, job_id: i64) -> anyhow::Result<Curve> {
        self.send(
            self.http.get(self.url(&format!("/jobs/{job_id}/curve"))),
            &format!("reading the curve of job {job_id}"),
        )
        .await
    }

    /// A campaign's iterations with their posteriors.
    pub async fn iterations(&self, id: i64) -> anyhow::Result<Vec<IterationView>> {
        let what = format!("reading the iterations of campaign {id}");
        self.send(
            self.http
                .get(self.url(&format!("/campaigns/{id}/iterations"))),
            &what,
        )
        .await
    }

    /// The latest posterior.
    pub async fn posterior(&self, id: i64) -> anyhow::Result<PosteriorView> {
        let what = format!("reading the posterior of campaign {id}");
        self.send(
            self.http
                .get(self.url(&format!("/campaigns/{id}/posterior"))),
            &what,
        )
        .await
    }
}
