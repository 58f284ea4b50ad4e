// `#/campaign/{id}`: status and actions, the iteration history, the
// posterior, the corner plot of one iteration's samples, and the curves.

import { get, getOrNull, post } from "./api.js";
import { h, num, duration, fill, table, svgFigure, downloadButton } from "./dom.js";
import { CanvasPainter, SvgPainter, chartSvg, cornerSize, drawCorner, fmt, OKABE_ITO } from "./plot.js";
import { posteriorCsv, samplesCsv, curvesCsv, modesOf, modesText, download } from "./csv.js";
import { curvesFigure, residualsFigure, voidRatioFigure, targetSpecs, jobKey } from "./curves.js";

/// Curves drawn as the posterior predictive: the heaviest samples of the iteration.
const PREDICTIVE = 12;

export function campaignView(el, id) {
  const summary = h("section", { id: "summary", "aria-label": "status" });
  const actions = h("section", { id: "actions", "aria-label": "actions" });
  const history = h("section", { id: "history" });
  const posterior = h("section", { id: "posterior" });
  const samples = h("section", { id: "samples" });
  const curves = h("section", { id: "curves" });
  fill(el, h("p", {}, h("a", { href: "#/campaigns" }, "← all campaigns")), summary, actions, history, posterior, samples, curves);
  let shown = null; // what the heavy sections were drawn for
  let status = null;
  let selected = null; // the iteration of the corner plot
  const state = {};

  const refresh = async () => {
    const [c, its] = await Promise.all([get(`/api/v1/campaigns/${id}`), get(`/api/v1/campaigns/${id}/iterations`)]);
    state.c = c;
    state.its = its;
    renderSummary(summary, c);
    if (c.status !== status) {
      status = c.status;
      renderActions(actions, c, refresh);
    }
    renderHistory(history, its, c.status);
    const finished = its.filter((it) => it.posterior).length;
    const key = `${finished}/${its.length}/${c.status}`;
    if (key !== shown) {
      shown = key;
      const latest = [...its].reverse().find((it) => it.posterior);
      if (selected === null || selected >= its.length || !its[selected].posterior) selected = latest ? latest.iteration : its.length - 1;
      const p = await getOrNull(`/api/v1/campaigns/${id}/posterior`);
      renderPosterior(posterior, c, p);
      const choose = (n) => {
        selected = n;
        return renderSamples(samples, state.c, state.its, n, choose);
      };
      await choose(selected);
      await renderCurves(curves, c, its, p);
    }
  };
  return refresh;
}

function renderSummary(el, c) {
  const max = c.spec.filter.max_iterations ?? "–";
  const row = (k, v, cls) => [h("dt", {}, k), h("dd", { class: cls }, v)];
  fill(
    el,
    h("h1", {}, `Campaign ${c.id}: ${c.name}`),
    h(
      "dl",
      { class: "facts" },
      row("model", c.spec.model.kind),
      row("status", c.status, `status ${c.status}`),
      row("iteration", `${c.iteration + 1} of ${max}`, "iteration"),
      row("this iteration", `${c.jobs.done} done, ${c.jobs.leased} running, ${c.jobs.queued} queued, ${c.jobs.failed} failed`, "jobs-now"),
      row("all iterations", `${c.jobs_total.done} done, ${c.jobs_total.leased} running, ${c.jobs_total.queued} queued, ${c.jobs_total.failed} failed`, "jobs-total"),
      row("ETA", duration(c.eta_s), "eta"),
      c.stop_reason ? row("stopped", c.stop_reason, "stop-reason") : [],
    ),
  );
}

/// Cancel (running) or extend (converged, finished): each asks first.
function renderActions(el, c, refresh) {
  const done = (msg) => fill(el.querySelector(".action-result") || el, msg);
  const items = [];
  if (c.status === "running") {
    items.push(
      h(
        "button",
        {
          type: "button",
          id: "cancel",
          class: "danger",
          onclick: async () => {
            if (!window.confirm(`Cancel campaign ${c.id} “${c.name}”? Its leased jobs go back to the queue and no more are handed out.`)) return;
            await post(`/api/v1/campaigns/${c.id}/cancel`);
            await refresh();
          },
        },
        "Cancel campaign…",
      ),
    );
  }
  if (c.status === "converged" || c.status === "finished") {
    const input = h("input", { id: "extend-n", type: "number", min: 1, max: 100, value: 1, "aria-label": "iterations to add" });
    items.push(
      h("label", { for: "extend-n" }, "Add iterations "),
      input,
      h(
        "button",
        {
          type: "button",
          id: "extend",
          onclick: async () => {
            const n = Number(input.value);
            if (!Number.isInteger(n) || n < 1 || n > 100) return done("iterations: expected a whole number from 1 to 100");
            if (!window.confirm(`Extend campaign ${c.id} “${c.name}” by ${n} iteration(s)? New jobs are queued from its posterior.`)) return;
            await post(`/api/v1/campaigns/${c.id}/extend`, { iterations: n });
            await refresh();
          },
        },
        "Extend…",
      ),
    );
  }
  fill(el, items, h("span", { class: "action-result", role: "status" }));
}

function renderHistory(el, its, status) {
  const now = Date.now() / 1000;
  const evidence = (p) => (p && p.log_evidence !== undefined && p.log_evidence !== null ? `${fmt(p.log_evidence)}${p.log_evidence_se ? ` ± ${fmt(p.log_evidence_se)}` : ""}` : "–");
  const rows = its.map((it) => {
    const total = it.jobs.done + it.jobs.failed + it.jobs.queued + it.jobs.leased;
    return [
      num(it.iteration),
      `${it.jobs.done} done, ${it.jobs.failed} failed of ${total}`,
      num(it.posterior ? it.posterior.ess : null),
      evidence(it.posterior),
      it.duration_s !== null ? duration(it.duration_s) : status === "running" ? `running for ${duration(now - it.started_at)}` : `not finished (${status})`,
    ];
  });
  const finished = its.filter((it) => it.posterior);
  const ess =
    finished.length >= 2
      ? svgFigure(
          "ess-figure",
          "Effective sample size after each iteration.",
          chartSvg({
            title: "Effective sample size",
            width: 420,
            height: 220,
            x: { label: "iteration (–)", integer: true },
            y: { label: "ESS (samples)" },
            series: [
              { kind: "line", x: finished.map((it) => it.iteration), y: finished.map((it) => it.posterior.ess), colour: OKABE_ITO.blue, width: 2 },
              { kind: "points", x: finished.map((it) => it.iteration), y: finished.map((it) => it.posterior.ess), colour: OKABE_ITO.blue, r: 3 },
            ],
          }),
          "ess.svg",
        )
      : null;
  fill(el, h("h2", {}, "Iterations"), table("Per iteration: jobs, effective sample size, log evidence where the filter gives it, wall time.", ["iteration", "jobs", "ESS", "log evidence", "wall time"], rows, { id: "iterations" }), ess);
}

function renderPosterior(el, c, p) {
  if (!p) {
    fill(el, h("h2", {}, "Posterior"), h("p", {}, "No posterior yet: iteration 0 is still running."));
    return;
  }
  const anyModes = Array.isArray(p.modes) && p.modes.length > 0;
  const rows = p.names.map((name, i) => {
    const r = [name, num(p.mean[i]), num(p.std[i]), `[${fmt(p.credible_intervals[i][0])}, ${fmt(p.credible_intervals[i][1])}]`, num(p.most_probable[i])];
    if (anyModes) r.push(modesText(modesOf(p, name), fmt) || "one mode");
    return r;
  });
  const header = ["parameter", "mean", "std", "95 % credible interval", "most probable"];
  if (anyModes) header.push("modes: mean ± std (mass)");
  fill(
    el,
    h("h2", {}, `Posterior after iteration ${p.iteration}`),
    p.low_ess ? h("p", { class: "warn" }, `Low effective sample size (${fmt(p.ess)}): the moments describe a handful of runs.`) : null,
    table(`ESS ${fmt(p.ess)}, likelihood width σ ${fmt(p.sigma)}.`, header, rows, { id: "posterior-table" }),
    downloadButton("Download posterior CSV", "download-posterior", `campaign-${c.id}-posterior.csv`, "text/csv", () => posteriorCsv(p)),
  );
}

const free = (c) => c.spec.parameters.map((q) => q.name);

async function renderSamples(el, c, its, n, onSelect) {
  const names = free(c);
  const list = await get(`/api/v1/campaigns/${c.id}/iterations/${n}/samples`);
  const select = h(
    "select",
    {
      id: "iteration-select",
      onchange: async (e) => {
        await onSelect(Number(e.target.value));
        document.getElementById("iteration-select")?.focus(); // keep the keyboard user's place
      },
    },
    its.map((it) => h("option", { value: it.iteration, selected: it.iteration === n }, `iteration ${it.iteration}${it.posterior ? "" : c.status === "running" ? " (running)" : " (not finished)"}`)),
  );
  const spec = {
    title: `Samples of iteration ${n} (${list.length}), coloured by weight`,
    names,
    logs: c.spec.parameters.map((q) => q.scale === "log"),
    points: list.map((s) => names.map((k) => s.parameters[k])),
    weights: list.map((s) => (s.weight === undefined ? null : s.weight)),
  };
  const width = Math.min(980, Math.max(360, el.clientWidth || 900));
  spec.size = Math.max(110, Math.min(200, Math.floor((width - 90) / Math.max(1, names.length))));
  const { width: cw, height: chh } = cornerSize(names.length, spec.size);
  const canvas = h("canvas", { id: "corner", role: "img", "aria-label": `corner plot of ${list.length} samples of iteration ${n} over ${names.join(", ")}` });
  const t0 = performance.now();
  const counts = drawCorner(new CanvasPainter(canvas, cw, chh), spec);
  const ms = performance.now() - t0;
  canvas.dataset.samples = String(list.length);
  canvas.dataset.panelPoints = JSON.stringify(counts);
  canvas.dataset.drawMs = ms.toFixed(1);
  const heaviest = [...list].filter((s) => s.weight !== null && s.weight !== undefined).sort((a, b) => b.weight - a.weight).slice(0, 8);
  fill(
    el,
    h("h2", {}, "Samples"),
    h("p", {}, h("label", { for: "iteration-select" }, "Iteration shown "), select, " ", downloadButton("Download samples CSV", "download-samples", `campaign-${c.id}-iteration-${n}-samples.csv`, "text/csv", () => samplesCsv(n, list, names))),
    h(
      "figure",
      {},
      canvas,
      h(
        "figcaption",
        {},
        `Lower panels: pairs of parameters, one point per sample, heavier samples drawn on top; diagonal: weighted marginal histograms. Drawn in ${ms.toFixed(0)} ms. `,
        h("button", { type: "button", class: "dl", id: "download-corner", onclick: () => downloadCorner(c, n, spec) }, "Download SVG"),
      ),
    ),
    heaviest.length
      ? table(
          "The heaviest samples of this iteration.",
          ["job", "weight", ...names, "state"],
          heaviest.map((s) => [h("td", {}, h("a", { href: `#/job/${s.job_id}`, class: "job-link" }, `job ${s.job_id}`)), num(s.weight), ...names.map((k) => num(s.parameters[k])), s.state]),
          { id: "heaviest" },
        )
      : h("p", {}, list.length ? h("a", { href: `#/job/${list[0].job_id}`, class: "job-link" }, `job ${list[0].job_id}`) : "No samples.", list.length ? " (no weights yet)" : ""),
  );
}

function downloadCorner(c, n, spec) {
  const { width, height } = cornerSize(spec.names.length, spec.size);
  const p = new SvgPainter(width, height, spec.title);
  drawCorner(p, spec);
  download(`campaign-${c.id}-iteration-${n}-corner.svg`, "image/svg+xml", p.svg());
}

/// Per target: the best run (the posterior's most probable set) and the predictive curves.
async function renderCurves(el, c, its, p) {
  const names = free(c);
  const finished = its.filter((it) => it.posterior);
  const many = c.spec.targets && c.spec.targets.length > 0;
  let all = [];
  let last = [];
  if (p && finished.length) {
    all = (await Promise.all(finished.map((it) => get(`/api/v1/campaigns/${c.id}/iterations/${it.iteration}/samples`)))).flat();
    last = await get(`/api/v1/campaigns/${c.id}/iterations/${finished[finished.length - 1].iteration}/samples`);
  }
  const same = (a, b) => Math.abs(a - b) <= 1e-12 * Math.max(Math.abs(a), Math.abs(b), 1e-300);
  const curve = (s) => getOrNull(`/api/v1/jobs/${s.job_id}/curve`);
  const width = Math.min(900, Math.max(360, el.clientWidth || 800));
  const parts = [h("h2", {}, "Curves")];
  const exported = [];
  for (const { name, spec } of targetSpecs(c.spec)) {
    const mine = (s) => !many || s.target === name;
    const matches = (s) => names.every((k, i) => jobKey(k, name) === undefined || same(s.parameters[jobKey(k, name)], p.most_probable[i]));
    const bestSample = all.find((s) => s.state === "done" && mine(s) && matches(s));
    const heavy = last.filter((s) => s.state === "done" && mine(s) && s.weight > 0).sort((a, b) => b.weight - a.weight).slice(0, PREDICTIVE);
    const best = bestSample ? { job_id: bestSample.job_id, curve: await curve(bestSample) } : null;
    const predictive = (await Promise.all(heavy.map(async (s) => ({ job_id: s.job_id, weight: s.weight, curve: await curve(s) })))).filter((q) => q.curve);
    const of = many ? ` (target ${name})` : "";
    const file = many ? `campaign-${c.id}-${name}` : `campaign-${c.id}`;
    const id = (base) => (many ? `${base}-${name}` : base);
    const main = curvesFigure(best ? `Best run (job ${best.job_id}) and the posterior predictive against the target${of}` : `Target${of}`, spec, best && best.curve, predictive, width);
    const resid = residualsFigure(`Residuals at the target's points${of}`, spec, best && best.curve, predictive, width);
    const voids = best && best.curve ? voidRatioFigure(`e, e_M and e_m along the best run (job ${best.job_id})${of}`, spec, best.curve, width) : null;
    exported.push(...(best ? [{ role: "best", target: name, ...best }] : []), ...predictive.map((q) => ({ role: "predictive", target: name, ...q })));
    parts.push(
      many ? h("h3", {}, `Target ${name}`) : null,
      best ? h("p", {}, "Best run: ", h("a", { href: `#/job/${best.job_id}`, class: "job-link", id: id("best-job") }, `job ${best.job_id}`)) : null,
      svgFigure(id("curves-figure"), `Target points (hollow, with ±1 s.d. bars when given), the best run, and the ${predictive.length} heaviest runs of the last finished iteration (faint, opacity by weight) with their weighted mean.`, main, `${file}-curves.svg`),
      resid ? svgFigure(id("residuals-figure"), "Simulated minus target at each target point.", resid, `${file}-residuals.svg`) : null,
      voids ? svgFigure(id("void-ratio-figure"), "Total, macro- and micro-porosity void ratios along the best run.", voids, `${file}-void-ratios.svg`) : null,
    );
  }
  fill(
    el,
    ...parts,
    exported.length
      ? h(
          "p",
          {},
          downloadButton("Download curves CSV", "download-curves-csv", `campaign-${c.id}-curves.csv`, "text/csv", () => curvesCsv(exported)),
          " ",
          downloadButton("Download curves JSON", "download-curves-json", `campaign-${c.id}-curves.json`, "application/json", () => JSON.stringify(exported, null, 1)),
        )
      : null,
  );
}
