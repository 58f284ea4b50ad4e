// `#/job/{id}`: one job's parameters, attempts, worker, curve, warnings and
// failure text.

import { get, getOrNull, getText } from "./api.js";
import { h, num, duration, fill, table, svgFigure, downloadButton } from "./dom.js";
import { jobCurveFigure, voidRatioFigure, targetSpecs, jobKey } from "./curves.js";

const when = (t) => (t === null || t === undefined ? "–" : new Date(t * 1000).toISOString().replace("T", " ").slice(0, 19) + " UTC");

export function jobView(el, id) {
  let drawn = null;
  return async () => {
    const job = await get(`/api/v1/jobs/${id}`);
    const key = `${job.state}/${job.attempts}/${job.failures}`;
    if (key === drawn) return;
    drawn = key;
    const [c, curve] = await Promise.all([get(`/api/v1/campaigns/${job.campaign_id}`), job.state === "done" ? getOrNull(`/api/v1/jobs/${id}/curve`) : null]);
    // Jobs run target fastest: the job's own target, its curve and model.
    const targets = targetSpecs(c.spec);
    const { name: target, spec } = targets[job.index % targets.length];
    const free = new Set(c.spec.parameters.map((q) => jobKey(q.name, target)).filter((k) => k !== undefined));
    const d = job.diagnostics;
    const worker = job.worker_id === null ? "–" : `${job.worker_name} on ${job.worker_host} (worker ${job.worker_id})`;
    const width = Math.min(900, Math.max(360, el.clientWidth || 800));
    const voids = curve ? voidRatioFigure(`e, e_M and e_m along job ${id}`, spec, curve, width) : null;
    fill(
      el,
      h("p", {}, h("a", { href: `#/campaign/${c.id}` }, `← campaign ${c.id}: ${c.name}`)),
      h("h1", {}, `Job ${id}`),
      table(
        "The job and its runs.",
        ["state", "iteration", "index", "seed", "attempts", "failures", "expired leases", "worker", "leased", "finished", "wall time"],
        [[h("td", { class: `status ${job.state}`, id: "job-state" }, job.state), num(job.iteration), num(job.index), String(job.seed), num(job.attempts), num(job.failures), num(job.lease_expiries), worker, when(job.leased_at), when(job.finished_at), d ? duration(d.wall_time_s) : "–"]],
        { id: "job-facts" },
      ),
      table(
        "Parameters (free ones searched by the filter, fixed ones from the campaign).",
        ["parameter", "value", "kind"],
        Object.entries(job.parameters).map(([k, v]) => [k, num(v), free.has(k) ? "free" : "fixed"]),
        { id: "job-parameters" },
      ),
      d && d.warnings.length ? h("section", { id: "warnings" }, h("h2", {}, "Warnings"), h("ul", {}, d.warnings.map((w) => h("li", {}, w)))) : null,
      job.last_error ? h("section", { id: "failure" }, h("h2", {}, "Last failure"), h("pre", {}, job.last_error)) : null,
      curve
        ? [
            svgFigure("job-curve-figure", "This run's curve against the target points (hollow).", jobCurveFigure(targets.length > 1 ? `Job ${id} against target ${target}` : `Job ${id} against the target`, spec, curve, width), `job-${id}-curve.svg`),
            voids ? svgFigure("job-void-ratio-figure", "Total, macro- and micro-porosity void ratios along this run.", voids, `job-${id}-void-ratios.svg`) : null,
            h(
              "p",
              {},
              downloadButton("Download curve CSV", "download-curve-csv", `job-${id}-curve.csv`, "text/csv", () => getText(`/api/v1/jobs/${id}/curve?format=csv`, "text/csv")),
              " ",
              downloadButton("Download curve JSON", "download-curve-json", `job-${id}-curve.json`, "application/json", () => JSON.stringify(curve)),
            ),
          ]
        : h("p", {}, job.state === "done" ? "No curve stored." : `No curve yet: the job is ${job.state}.`),
    );
  };
}
