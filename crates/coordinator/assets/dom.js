// Small DOM helpers shared by the views: element building, tables, figure
// containers with their downloads, and formatting.

import { fmt } from "./plot.js";
import { download } from "./csv.js";

/// An element: h("td", {class: "n"}, "text", child, ...). Text is never parsed as HTML.
export function h(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) e.append(c instanceof Node ? c : String(c));
  return e;
}

/// A table with a caption, a header row and body rows (arrays of cells).
export function table(caption, header, body, attrs = {}) {
  return h(
    "table",
    attrs,
    h("caption", {}, caption),
    h("thead", {}, h("tr", {}, header.map((c) => h("th", { scope: "col" }, c)))),
    h("tbody", {}, body.map((r) => h("tr", {}, r.map((c) => (c instanceof Node && c.tagName === "TD" ? c : h("td", {}, c)))))),
  );
}

/// A number cell, right-aligned, full precision in its title.
export function num(v) {
  return h("td", { class: "n", title: v === null || v === undefined ? null : String(v) }, fmt(v));
}

/// Seconds as "2 h 5 min", "3 min 20 s", "12 s".
export function duration(s) {
  if (s === null || s === undefined || !Number.isFinite(s)) return "–";
  if (s < 10) return `${fmt(s)} s`;
  const r = Math.round(s);
  if (r >= 3600) return `${Math.floor(r / 3600)} h ${Math.round((r % 3600) / 60)} min`;
  if (r >= 60) return `${Math.floor(r / 60)} min ${r % 60} s`;
  return `${r} s`;
}

/// A figure: an SVG string shown inline, with a "download SVG" button.
export function svgFigure(id, caption, svg, fileName) {
  const holder = h("div", { class: "svg-holder" });
  holder.innerHTML = svg; // built by SvgPainter, every text escaped
  return h(
    "figure",
    { id },
    holder,
    h("figcaption", {}, caption, " ", h("button", { type: "button", class: "dl", onclick: () => download(fileName, "image/svg+xml", svg) }, "Download SVG")),
  );
}

/// A download button whose text is built when pressed.
export function downloadButton(label, id, fileName, type, build) {
  return h("button", { type: "button", class: "dl", id, onclick: async () => download(fileName, type, await build()) }, label);
}

/// Replaces the children of `el`.
export function fill(el, ...children) {
  el.replaceChildren(...children.flat().filter((c) => c !== null && c !== undefined));
}
