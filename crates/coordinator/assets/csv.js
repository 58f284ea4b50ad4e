// Downloads built in the page from what the API returned, so each file says
// exactly what the page shows (numbers written in full, round-tripping).

const cell = (v) => {
  if (v === null || v === undefined) return "";
  const s = String(v);
  return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
};

const rows = (header, lines) => [header, ...lines].map((r) => r.map(cell).join(",")).join("\n") + "\n";

/// A posterior (`GET /campaigns/{id}/posterior`): one row per parameter;
/// a `modes` column when the filter found a parameter with separate modes.
export function posteriorCsv(p) {
  const modes = Array.isArray(p.modes) && p.modes.length ? p.modes : null;
  const header = ["parameter", "mean", "std", "ci95_lo", "ci95_hi", "most_probable"];
  if (modes) header.push("modes");
  return rows(
    header,
    p.names.map((name, i) => {
      const r = [name, p.mean[i], p.std[i], p.credible_intervals[i][0], p.credible_intervals[i][1], p.most_probable[i]];
      if (modes) r.push(modesText(modesOf(p, name), String));
      return r;
    }),
  );
}

/// The separate modes of parameter `name` (`[{mass, mean, std}]`), or `[]`.
export function modesOf(p, name) {
  const entry = (p.modes || []).find((m) => m.name === name);
  return entry ? entry.modes : [];
}

/// Modes as "mean ± std (mass)", separated by "; ".
export function modesText(modes, num) {
  return modes.map((m) => `${num(m.mean)} ± ${num(m.std)} (${num(m.mass)})`).join("; ");
}

/// Samples of one iteration (`GET .../iterations/{n}/samples`).
export function samplesCsv(iteration, samples, names) {
  return rows(
    ["iteration", "index", "job_id", "state", "weight", ...names, "attempts", "failures", "last_error"],
    samples.map((s) => [iteration, s.index, s.job_id, s.state, s.weight, ...names.map((n) => s.parameters[n]), s.attempts, s.failures, s.last_error]),
  );
}

/// Curves of several jobs in long form: job_id, x, y and the extra series.
export function curvesCsv(curves) {
  const extra = [...new Set(curves.flatMap(({ curve }) => Object.keys(curve.series || {})))].sort();
  const lines = [];
  for (const { job_id, curve } of curves) {
    curve.x.forEach((x, i) => lines.push([job_id, x, curve.y[i], ...extra.map((k) => (curve.series?.[k] || [])[i])]));
  }
  return rows(["job_id", "x", "y", ...extra], lines);
}

/// Offers `text` as a file download.
export function download(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}
