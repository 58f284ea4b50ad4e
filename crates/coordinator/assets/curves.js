// The curve figures: what a campaign's x and y are (with units), simulated
// curves against the target, residuals, and the void-ratio split of a DEM run.

import { OKABE_ITO, chartSvg } from "./plot.js";

const X_AXES = {
  sigma_zz_pa: { label: "vertical stress σ_v (kPa)", log: true, scale: 1e-3 },
  time_s: { label: "time t (s)", log: false, scale: 1 },
  step: { label: "steps since the stage began (–)", log: false, scale: 1 },
  delta0: { label: "penetration depth δ0 (–)", log: false, scale: 1 },
};
const Y_AXES = { e: "void ratio e (–)", volumetric_strain: "volumetric strain ε_v (–)" };

/// The axes of a campaign's curves, from its model.
export function curveAxes(model) {
  if (model.kind === "command") {
    return { x: { label: `${model.x_column} (model units)`, log: false, scale: 1 }, y: `${model.y_column} (model units)` };
  }
  const o = model.observable || {};
  return { x: X_AXES[o.x || "sigma_zz_pa"], y: Y_AXES[o.y || "e"] };
}

/// y of `curve` at `x`, linear between neighbours (on log x for a log axis);
/// null outside the curve.
export function interpolate(curve, x, log) {
  const f = log ? Math.log : (v) => v;
  const xs = curve.x;
  for (let i = 0; i + 1 < xs.length; i++) {
    const [a, b] = [xs[i], xs[i + 1]];
    if ((x - a) * (x - b) <= 0) {
      if (a === b) return curve.y[i];
      const t = (f(x) - f(a)) / (f(b) - f(a));
      return curve.y[i] + t * (curve.y[i + 1] - curve.y[i]);
    }
  }
  return xs.length === 1 && xs[0] === x ? curve.y[0] : null;
}

/// The target points, with ±1 s.d. bars (one short line each) when the target has `y_err`.
const target = (t) => [
  ...(t.y_err || []).map((e, i) => ({ kind: "line", x: [t.x[i], t.x[i]], y: [t.y[i] - e, t.y[i] + e], colour: OKABE_ITO.black, width: 1, cls: "target-err" })),
  { label: t.y_err ? "target (± 1 s.d.)" : "target", kind: "points", x: t.x, y: t.y, colour: OKABE_ITO.black, cls: "target", hollow: true, r: 4 },
];

/// Each target of a campaign as a campaign of its own: `{name, spec}` with the
/// target's curve as `spec.target` and its model keys merged over `spec.model`.
/// A single `target` is one, named "target".
export function targetSpecs(spec) {
  if (!spec.targets || !spec.targets.length) return [{ name: "target", spec }];
  const merge = (a, b) => {
    const out = { ...a };
    for (const [k, v] of Object.entries(b || {})) out[k] = v && typeof v === "object" && !Array.isArray(v) && a[k] && typeof a[k] === "object" ? merge(a[k], v) : v;
    return out;
  };
  return spec.targets.map((t) => ({ name: t.name, spec: { ...spec, model: merge(spec.model, t.model), target: { x: t.x, y: t.y, y_err: t.y_err } } }));
}

/// The value of free parameter `name` a job of target `target` receives under its own name
/// (`delta0@nacl` reaches target nacl's jobs as `delta0`), or undefined for another target's.
export function jobKey(name, target) {
  const at = name.indexOf("@");
  if (at < 0) return name;
  return name.slice(at + 1) === target ? name.slice(0, at) : undefined;
}

/// Simulated curves against the target: `best` (or null), and `predictive`
/// as [{curve, weight}] drawn faint with their weighted mean at the target's x.
export function curvesFigure(title, spec, best, predictive, width) {
  const ax = curveAxes(spec.model);
  const series = [];
  const wmax = Math.max(0, ...predictive.map((p) => p.weight));
  for (const p of predictive) {
    series.push({ kind: "line", x: p.curve.x, y: p.curve.y, colour: OKABE_ITO.skyBlue, width: 1, opacity: 0.2 + 0.6 * (wmax ? p.weight / wmax : 0), cls: "predictive" });
  }
  const mean = predictiveMean(spec.target, predictive, ax.x.log);
  if (mean) series.push({ label: "posterior predictive mean", kind: "line", x: mean.x, y: mean.y, colour: OKABE_ITO.blue, width: 2, dash: "6 3" });
  if (best) series.push({ label: "best run", kind: "line", x: best.x, y: best.y, colour: OKABE_ITO.vermillion, width: 2, cls: "best" });
  series.push(...target(spec.target));
  return chartSvg({ title, width, height: 340, x: ax.x, y: { label: ax.y, log: false }, series });
}

/// The weighted mean of `predictive` at the target's x (where every curve reaches).
export function predictiveMean(t, predictive, log) {
  const total = predictive.reduce((a, p) => a + p.weight, 0);
  if (!predictive.length || !(total > 0)) return null;
  const x = [];
  const y = [];
  t.x.forEach((xi) => {
    const ys = predictive.map((p) => interpolate(p.curve, xi, log));
    if (ys.some((v) => v === null)) return;
    x.push(xi);
    y.push(ys.reduce((a, v, k) => a + v * predictive[k].weight, 0) / total);
  });
  return x.length ? { x, y } : null;
}

/// Residuals (simulated − target) at the target's x of the best run and the predictive mean.
export function residualsFigure(title, spec, best, predictive, width) {
  const ax = curveAxes(spec.model);
  const t = spec.target;
  const series = [];
  const resid = (c) => {
    const x = [];
    const y = [];
    t.x.forEach((xi, i) => {
      const v = interpolate(c, xi, ax.x.log);
      if (v !== null) {
        x.push(xi);
        y.push(v - t.y[i]);
      }
    });
    return { x, y };
  };
  const mean = predictiveMean(t, predictive, ax.x.log);
  if (mean) series.push({ label: "predictive mean − target", kind: "points", ...resid(mean), colour: OKABE_ITO.blue, r: 3 });
  if (best) series.push({ label: "best run − target", kind: "points", ...resid(best), colour: OKABE_ITO.vermillion, r: 3.5, cls: "residual" });
  if (!series.length) return null;
  return chartSvg({ title, width, height: 220, x: ax.x, y: { label: `residual of ${ax.y}` }, series, zero: true });
}

/// e, e_M and e_m along one DEM run (its `e_macro` and `e_micro` series), or null.
export function voidRatioFigure(title, spec, curve, width) {
  const s = curve.series || {};
  if (!s.e_macro && !s.e_micro) return null;
  const ax = curveAxes(spec.model);
  const series = [];
  if ((spec.model.observable?.y || "e") === "e") series.push({ label: "e (total)", kind: "line", x: curve.x, y: curve.y, colour: OKABE_ITO.black, width: 2 });
  if (s.e_macro) series.push({ label: "e_M (macro)", kind: "line", x: curve.x, y: s.e_macro, colour: OKABE_ITO.orange, width: 2, dash: "6 3" });
  if (s.e_micro) series.push({ label: "e_m (micro)", kind: "line", x: curve.x, y: s.e_micro, colour: OKABE_ITO.green, width: 2, dash: "2 2" });
  return chartSvg({ title, width, height: 300, x: ax.x, y: { label: "void ratio (–)" }, series });
}

/// A single job's curve against the target.
export function jobCurveFigure(title, spec, curve, width) {
  const ax = curveAxes(spec.model);
  const series = [{ label: "this run", kind: "line", x: curve.x, y: curve.y, colour: OKABE_ITO.vermillion, width: 2 }, ...target(spec.target)];
  return chartSvg({ title, width, height: 320, x: ax.x, y: { label: ax.y }, series });
}
