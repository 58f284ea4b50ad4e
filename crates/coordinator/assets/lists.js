// The campaigns list and the workers table, refreshed in place on every poll.

import { get } from "./api.js";
import { h, num, duration, fill, table } from "./dom.js";

function maxIterations(c) {
  return c.spec.filter.max_iterations ?? "–";
}

/// `#/campaigns`.
export function campaignsView(el) {
  const body = h("tbody", {});
  fill(
    el,
    h("h1", {}, "Campaigns"),
    h(
      "table",
      { id: "campaigns" },
      h("caption", {}, "Every campaign of this coordinator; job counts over all iterations, updated live."),
      h("thead", {}, h("tr", {}, ["id", "name", "model", "status", "iteration", "done", "running", "queued", "failed", "ETA"].map((c) => h("th", { scope: "col" }, c)))),
      body,
    ),
  );
  return async () => {
    const list = await get("/api/v1/campaigns");
    fill(
      body,
      list.length
        ? list.map((c) =>
            h(
              "tr",
              { "data-campaign": c.id },
              h("td", { class: "n" }, c.id),
              h("td", {}, h("a", { href: `#/campaign/${c.id}` }, c.name)),
              h("td", {}, c.spec.model.kind),
              h("td", { class: `status ${c.status}` }, c.status),
              h("td", { class: "n iteration" }, `${c.iteration + 1} of ${maxIterations(c)}`),
              h("td", { class: "n done" }, c.jobs_total.done),
              h("td", { class: "n running" }, c.jobs_total.leased),
              h("td", { class: "n queued" }, c.jobs_total.queued),
              h("td", { class: "n failed" }, c.jobs_total.failed),
              h("td", { class: "n eta" }, duration(c.eta_s)),
            ),
          )
        : h("tr", {}, h("td", { colspan: 10 }, "No campaigns yet: submit one with `smectite campaign submit`.")),
    );
  };
}

/// `#/workers`.
export function workersView(el) {
  const holder = h("div", {});
  fill(el, h("h1", {}, "Workers"), holder);
  return async () => {
    const now = Date.now() / 1000;
    const ws = await get("/api/v1/workers");
    fill(
      holder,
      table(
        "Registered workers. Last seen: the worker's last lease request; done: accepted results; failed: simulation failures it reported.",
        ["id", "name", "host", "slots", "leases now", "last seen", "done", "failed", "registered"],
        ws.map((w) => [
          num(w.worker_id),
          w.name,
          w.host,
          num(w.slots),
          num(w.leases),
          `${duration(now - w.last_seen_at)} ago`,
          num(w.done),
          num(w.failed),
          new Date(w.registered_at * 1000).toISOString().replace("T", " ").slice(0, 19) + " UTC",
        ]),
        { id: "workers" },
      ),
    );
  };
}
