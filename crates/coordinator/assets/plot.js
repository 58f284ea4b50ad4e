// Figures drawn by hand: one drawing code for two painters, an SVG string
// (the page's line charts and every "download SVG") and a canvas (the corner
// plot, whose thousands of points an SVG DOM would draw slowly).
//
// Colours: the Okabe–Ito palette for categories (distinct under the common
// colour-vision deficiencies) and viridis for the weight scale (perceptually
// uniform, readable in greyscale and by deuteranopes and protanopes).

export const OKABE_ITO = {
  black: "#000000",
  orange: "#E69F00",
  skyBlue: "#56B4E9",
  green: "#009E73",
  yellow: "#F0E442",
  blue: "#0072B2",
  vermillion: "#D55E00",
  purple: "#CC79A7",
};

// Viridis at nine evenly spaced stops (matplotlib's table), interpolated.
const VIRIDIS = ["#440154", "#472d7b", "#3b528b", "#2c728e", "#21918c", "#28ae80", "#5ec962", "#addc30", "#fde725"]
  .map((h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16)));

/// Viridis at t in [0, 1].
export function viridis(t) {
  const u = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(u));
  const f = u - i;
  const c = VIRIDIS[i].map((a, k) => Math.round(a + f * (VIRIDIS[i + 1][k] - a)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

/// A number with three significant digits, without trailing zeros.
export function fmt(v) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(2).replace(/\.?0+e/, "e");
  return String(Number(v.toPrecision(3)));
}

// ---- scales ---------------------------------------------------------------

/// A map from data [lo, hi] to pixels [p0, p1], linear or logarithmic.
export function scale(lo, hi, p0, p1, log) {
  const f = log ? Math.log10 : (v) => v;
  let a = f(lo);
  let b = f(hi);
  if (!(b > a)) {
    const pad = a === 0 || !Number.isFinite(a) ? 1 : Math.abs(a) * 0.05;
    a -= pad;
    b += pad;
  }
  const s = (v) => p0 + ((f(v) - a) / (b - a)) * (p1 - p0);
  s.log = log;
  s.domain = log ? [10 ** a, 10 ** b] : [a, b];
  s.ticks = () => (log ? logTicks(10 ** a, 10 ** b) : linearTicks(a, b));
  s.integer = () => {
    const t = s.ticks().filter(Number.isInteger);
    s.ticks = () => t;
    return s;
  };
  return s;
}

function linearTicks(a, b) {
  const raw = (b - a) / 5;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const out = [];
  for (let v = Math.ceil(a / step) * step; v <= b + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function logTicks(lo, hi) {
  const out = [];
  const d0 = Math.floor(Math.log10(lo));
  const d1 = Math.ceil(Math.log10(hi));
  const mults = d1 - d0 <= 2 ? [1, 2, 5] : [1];
  for (let d = d0; d <= d1; d++) for (const m of mults) {
    const v = m * 10 ** d;
    if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) out.push(v);
  }
  return out.length >= 2 ? out : linearTicks(lo, hi);
}

/// [min, max] of the finite (and, on a log axis, positive) values.
export function extent(values, log) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of values) {
    if (!Number.isFinite(v) || (log && v <= 0)) continue;
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  return lo <= hi ? [lo, hi] : log ? [1, 10] : [0, 1];
}

// ---- painters -------------------------------------------------------------

const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);

/// Draws into an SVG document string.
export class SvgPainter {
  constructor(width, height, title) {
    this.width = width;
    this.height = height;
    this.parts = [`<title>${esc(title)}</title>`, `<rect width="${width}" height="${height}" fill="#fff"/>`];
  }
  line(x1, y1, x2, y2, colour, width = 1, dash = "") {
    this.parts.push(`<line x1="${x1.toFixed(1)}" y1="${y1.toFixed(1)}" x2="${x2.toFixed(1)}" y2="${y2.toFixed(1)}" stroke="${colour}" stroke-width="${width}"${dash ? ` stroke-dasharray="${dash}"` : ""}/>`);
  }
  polyline(pts, colour, width = 1.5, opacity = 1, cls = "", dash = "") {
    const d = pts.map(([x, y]) => `${x.toFixed(1)},${y.toFixed(1)}`).join(" ");
    this.parts.push(`<polyline class="${cls}" points="${d}" fill="none" stroke="${colour}" stroke-width="${width}" stroke-opacity="${opacity}"${dash ? ` stroke-dasharray="${dash}"` : ""}/>`);
  }
  rect(x, y, w, h, fill, stroke = "none") {
    this.parts.push(`<rect x="${x.toFixed(1)}" y="${y.toFixed(1)}" width="${Math.max(0, w).toFixed(1)}" height="${Math.max(0, h).toFixed(1)}" fill="${fill}" stroke="${stroke}"/>`);
  }
  point(x, y, colour, r = 2, cls = "", hollow = false) {
    const paint = hollow ? `fill="#fff" stroke="${colour}" stroke-width="1.5"` : `fill="${colour}"`;
    this.parts.push(`<circle class="${cls}" cx="${x.toFixed(1)}" cy="${y.toFixed(1)}" r="${r}" ${paint}/>`);
  }
  text(x, y, s, { anchor = "middle", rotate = false, size = 11, colour = "#222", baseline = "auto" } = {}) {
    const rot = rotate ? ` transform="rotate(-90 ${x.toFixed(1)} ${y.toFixed(1)})"` : "";
    this.parts.push(`<text x="${x.toFixed(1)}" y="${y.toFixed(1)}" font-size="${size}" font-family="sans-serif" text-anchor="${anchor}" dominant-baseline="${baseline}" fill="${colour}"${rot}>${esc(s)}</text>`);
  }
  svg() {
    return `<svg xmlns="http://www.w3.org/2000/svg" width="${this.width}" height="${this.height}" viewBox="0 0 ${this.width} ${this.height}" role="img">${this.parts.join("")}</svg>`;
  }
}

/// Draws onto a 2D canvas (device-pixel sharp).
export class CanvasPainter {
  constructor(canvas, width, height) {
    const ratio = window.devicePixelRatio || 1;
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(height * ratio);
    canvas.style.width = `${width}px`;
    canvas.style.height = `${height}px`;
    this.g = canvas.getContext("2d");
    this.g.setTransform(ratio, 0, 0, ratio, 0, 0);
    this.g.fillStyle = "#fff";
    this.g.fillRect(0, 0, width, height);
  }
  line(x1, y1, x2, y2, colour, width = 1, dash = "") {
    const g = this.g;
    g.strokeStyle = colour;
    g.lineWidth = width;
    g.setLineDash(dash ? dash.split(" ").map(Number) : []);
    g.beginPath();
    g.moveTo(x1, y1);
    g.lineTo(x2, y2);
    g.stroke();
  }
  polyline(pts, colour, width = 1.5, opacity = 1) {
    const g = this.g;
    g.globalAlpha = opacity;
    g.strokeStyle = colour;
    g.lineWidth = width;
    g.setLineDash([]);
    g.beginPath();
    pts.forEach(([x, y], i) => (i ? g.lineTo(x, y) : g.moveTo(x, y)));
    g.stroke();
    g.globalAlpha = 1;
  }
  rect(x, y, w, h, fill, stroke = "none") {
    if (fill !== "none") {
      this.g.fillStyle = fill;
      this.g.fillRect(x, y, w, h);
    }
    if (stroke !== "none") {
      this.g.strokeStyle = stroke;
      this.g.lineWidth = 1;
      this.g.setLineDash([]);
      this.g.strokeRect(x, y, w, h);
    }
  }
  point(x, y, colour, r = 2) {
    // A square: tens of thousands per frame stay fast.
    this.g.fillStyle = colour;
    this.g.fillRect(x - r, y - r, 2 * r, 2 * r);
  }
  text(x, y, s, { anchor = "middle", rotate = false, size = 11, colour = "#222", baseline = "alphabetic" } = {}) {
    const g = this.g;
    g.save();
    g.translate(x, y);
    if (rotate) g.rotate(-Math.PI / 2);
    g.font = `${size}px sans-serif`;
    g.fillStyle = colour;
    g.textAlign = { start: "left", middle: "center", end: "right" }[anchor];
    g.textBaseline = baseline === "auto" ? "alphabetic" : baseline;
    g.fillText(s, 0, 0);
    g.restore();
  }
}

// ---- axes -----------------------------------------------------------------

/// A frame with ticks and labels for scales sx (bottom) and sy (left).
function axes(p, sx, sy, box, xlabel, ylabel, { xTicks = true, yTicks = true } = {}) {
  const [x0, y0, x1, y1] = box;
  for (const t of sx.ticks()) {
    const x = sx(t);
    p.line(x, y0, x, y1, "#eee");
    if (xTicks) {
      p.line(x, y1, x, y1 + 4, "#444");
      p.text(x, y1 + 15, fmt(t), { size: 10 });
    }
  }
  for (const t of sy.ticks()) {
    const y = sy(t);
    p.line(x0, y, x1, y, "#eee");
    if (yTicks) {
      p.line(x0 - 4, y, x0, y, "#444");
      p.text(x0 - 6, y + 3, fmt(t), { anchor: "end", size: 10 });
    }
  }
  p.rect(x0, y0, x1 - x0, y1 - y0, "none", "#444");
  if (xlabel) p.text((x0 + x1) / 2, y1 + 32, xlabel, { size: 12 });
  if (ylabel) p.text(x0 - 44, (y0 + y1) / 2, ylabel, { rotate: true, size: 12 });
}

/// Draws a chart of line and point series on painter `p`.
///
/// spec: {title, width, height, x: {label, log, scale}, y: {label, log},
/// series: [{label, x, y, colour, kind: "line"|"points", width, opacity, dash, cls, hollow}],
/// zero: draw y = 0 (residuals)}. `x.scale` multiplies x for display (Pa → kPa).
export function drawChart(p, spec) {
  const { width, height } = spec;
  const box = [64, 28, width - 16, height - 44];
  const k = spec.x.scale || 1;
  const xs = spec.series.flatMap((s) => s.x.map((v) => v * k));
  const ys = spec.series.flatMap((s) => s.y);
  const [xl, xh] = extent(xs, spec.x.log);
  const [yl, yh] = extent(ys.concat(spec.zero ? [0] : []), spec.y.log);
  const sx = scale(xl, xh, box[0], box[2], spec.x.log);
  if (spec.x.integer) sx.integer();
  const padY = (yh - yl) * 0.05 || 0.05;
  const sy = spec.y.log ? scale(yl, yh, box[3], box[1], true) : scale(yl - padY, yh + padY, box[3], box[1], false);
  p.text(box[0], 16, spec.title, { anchor: "start", size: 13 });
  axes(p, sx, sy, box, spec.x.label, spec.y.label);
  if (spec.zero) p.line(box[0], sy(0), box[2], sy(0), "#444", 1, "4 3");
  const ok = (x, y) => Number.isFinite(x) && Number.isFinite(y) && (!spec.x.log || x > 0) && (!spec.y.log || y > 0);
  for (const s of spec.series) {
    const pts = [];
    s.x.forEach((x, i) => {
      if (ok(x * k, s.y[i])) pts.push([sx(x * k), sy(s.y[i])]);
    });
    if (s.kind === "points") pts.forEach(([x, y]) => p.point(x, y, s.colour, s.r || 3.5, s.cls || "", s.hollow));
    else if (pts.length) p.polyline(pts, s.colour, s.width || 1.5, s.opacity ?? 1, s.cls || "", s.dash || "");
  }
  // Legend: labelled series, top right.
  const labelled = spec.series.filter((s) => s.label);
  if (labelled.length) p.rect(box[2] - 156, box[1] + 2, 152, labelled.length * 15 + 6, "rgba(255,255,255,0.85)", "#ccc");
  labelled.forEach((s, i) => {
    const y = box[1] + 14 + i * 15;
    const x = box[2] - 150;
    if (s.kind === "points") p.point(x + 9, y - 4, s.colour, 3.5, "", s.hollow);
    else p.line(x, y - 4, x + 18, y - 4, s.colour, 2, s.dash || "");
    p.text(x + 24, y, s.label, { anchor: "start", size: 11 });
  });
}

/// The chart as an SVG string.
export function chartSvg(spec) {
  const p = new SvgPainter(spec.width, spec.height, spec.title);
  drawChart(p, spec);
  return p.svg();
}

// ---- corner plot ----------------------------------------------------------

/// A corner plot on painter `p`: weighted histograms on the diagonal, the
/// samples below it coloured by weight (heaviest drawn last), a weight
/// colour bar. Returns the number of points drawn in each scatter panel.
///
/// spec: {title, size (px per panel), names, logs (per parameter),
/// points: [[v0, v1, ...], ...], weights: [w or null, ...]}
export function drawCorner(p, spec) {
  const n = spec.names.length;
  const cell = spec.size;
  const left = 70;
  const top = 30;
  const counts = [];
  const order = spec.points.map((_, i) => i).sort((a, b) => (spec.weights[a] ?? -1) - (spec.weights[b] ?? -1));
  const weighted = spec.weights.some((w) => w !== null);
  const wmax = weighted ? Math.max(0, ...spec.weights.filter((w) => w !== null)) : 0;
  const colour = (w) => (w === null || wmax === 0 ? "#999999" : viridis(w / wmax));
  // Smaller points as samples grow, so ten thousand still show structure.
  const radius = Math.min(2.5, Math.max(0.6, 2.5 * Math.sqrt(200 / Math.max(1, spec.points.length))));
  const scales = spec.names.map((_, j) => {
    const [lo, hi] = extent(spec.points.map((pt) => pt[j]), spec.logs[j]);
    // 4 % margins (on the axis's own scale), so no sample sits on the frame.
    const f = spec.logs[j] ? Math.log10 : (v) => v;
    const g = spec.logs[j] ? (v) => 10 ** v : (v) => v;
    const pad = (f(hi) - f(lo)) * 0.04;
    return (p0, p1) => scale(g(f(lo) - pad), g(f(hi) + pad), p0, p1, spec.logs[j]);
  });
  p.text(left, 18, spec.title, { anchor: "start", size: 13 });
  for (let r = 0; r < n; r++) {
    for (let c = 0; c <= r; c++) {
      const x0 = left + c * cell;
      const y0 = top + r * cell;
      const box = [x0 + 4, y0 + 4, x0 + cell - 4, y0 + cell - 4];
      const sx = scales[c](box[0], box[2]);
      const label = (j) => spec.names[j] + (spec.logs[j] ? " (log)" : "");
      const xlabel = r === n - 1 ? label(c) : "";
      if (r === c) {
        const bins = histogram(spec.points.map((pt) => pt[c]), spec.weights, sx, 24);
        const hmax = Math.max(...bins.map((b) => b.h)) || 1;
        const sy = scale(0, hmax * 1.1, box[3], box[1], false);
        axes(p, sx, sy, box, xlabel, c === 0 ? (weighted ? "weight" : "samples") : "", { xTicks: r === n - 1, yTicks: false });
        for (const b of bins) p.rect(b.x0, sy(b.h), b.x1 - b.x0 - 0.5, box[3] - sy(b.h), OKABE_ITO.blue);
        continue;
      }
      const sy = scales[r](box[3], box[1]);
      axes(p, sx, sy, box, xlabel, c === 0 ? label(r) : "", { xTicks: r === n - 1, yTicks: c === 0 });
      let drawn = 0;
      for (const i of order) {
        const pt = spec.points[i];
        const x = sx(pt[c]);
        const y = sy(pt[r]);
        if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
        p.point(x, y, colour(spec.weights[i]), radius, "sample");
        drawn += 1;
      }
      counts.push(drawn);
    }
  }
  // The weight colour bar, right of the top panels.
  const bx = left + Math.max(1, n) * cell - 150;
  const by = top + 10;
  if (!weighted) {
    p.rect(bx, by, 12, 10, "#999999");
    p.text(bx + 18, by + 9, "not weighted yet", { anchor: "start", size: 10 });
    return counts;
  }
  for (let i = 0; i < 100; i++) p.rect(bx + i * 1.2, by, 1.3, 10, viridis(i / 99));
  p.text(bx, by + 24, "0", { anchor: "start", size: 10 });
  p.text(bx + 120, by + 24, `${fmt(wmax)} (max weight)`, { anchor: "end", size: 10 });
  p.text(bx + 60, by - 4, "weight (viridis)", { size: 10 });
  return counts;
}

/// Weighted histogram of `values` over their own pixel range (bins even on
/// the axis's scale, so log axes get log bins). Unweighted samples count 1.
function histogram(values, weights, sx, nbins) {
  const [p0, p1] = extent(values.map(sx), false);
  if (!(p1 > p0)) return [{ x0: p0 - 2, x1: p0 + 2, h: values.length ? 1 : 0 }];
  const bins = Array.from({ length: nbins }, (_, i) => ({ x0: p0 + ((p1 - p0) * i) / nbins, x1: p0 + ((p1 - p0) * (i + 1)) / nbins, h: 0 }));
  const any = weights.some((w) => w !== null);
  values.forEach((v, i) => {
    const x = sx(v);
    if (!Number.isFinite(x)) return;
    const b = Math.min(nbins - 1, Math.max(0, Math.floor(((x - p0) / (p1 - p0)) * nbins)));
    bins[b].h += any ? weights[i] ?? 0 : 1;
  });
  return bins;
}

/// The pixel size of a corner plot of n parameters.
export function cornerSize(n, cell) {
  return { width: 70 + Math.max(1, n) * cell + 20, height: 30 + Math.max(1, n) * cell + 40 };
}
