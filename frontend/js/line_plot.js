// Line plots on a canvas: series against a shared x, ticks, titles, a legend on the right,
// optional shaded x-bands (a rollout's contact phases) and an optional log-scaled y axis.
// The drawn ranges and series go into the canvas's data-* attributes for the browser tests.

import { formatTicks, ticks } from "./heatmap.js";

// the least margins; the left grows with the y ticks' labels and the right with the legend's
export const MARGIN = { left: 64, right: 150, top: 26, bottom: 44 };
const LEGEND_MAX = 0.34;                 // of the canvas width, at most
// JSON's null (a value that was not finite) as NaN, which breaks a line; "name [unit]".
export const nullToNaN = (v) => (v === null ? NaN : v);
export const withUnit = (name, unit) => (unit ? `${name} [${unit}]` : name);
export const COLOURS = ["#2e6bd8", "#d8572e", "#1a8a4a", "#8a3fc4", "#c49a00", "#0f9aa8", "#c43f7a", "#5c6370"];

function range(series, value) {
  let lo = Infinity, hi = -Infinity;
  for (const s of series) for (const raw of s.values) {
    const v = value(raw);
    if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  }
  if (!(lo <= hi)) return [0, 1];
  if (hi - lo < 1e-12) return [lo - 1, hi + 1];
  const pad = (hi - lo) * 0.05;
  return [lo - pad, hi + pad];
}

const labelled = (vs) => { const labels = formatTicks(vs); return vs.map((v, i) => [v, labels[i]]); };

// Tick positions in plotted units (log10 of the value when logY) and their labels. On a log
// axis: powers of ten (every few) beyond about two and a half decades, 1, 2 and 5 in each
// decade within them, and where those are fewer than three (an axis of about a decade or
// less) round values as a linear axis has, placed logarithmically.
export function yTicks(y0, y1, logY) {
  if (!logY) return labelled(ticks(y0, y1, 6));
  const span = y1 - y0;
  const mantissas = span <= 2.5 ? [1, 2, 5] : [1];
  const every = mantissas.length > 1 ? 1 : Math.ceil(span / 7);
  let vs = [];
  for (let k = Math.floor(y0); k <= Math.ceil(y1); k += every) {
    for (const m of mantissas) if (Math.log10(m) + k >= y0 && Math.log10(m) + k <= y1) vs.push(m * 10 ** k);
  }
  // ticks() steps up to twice the step asked for: seven asked give three at least
  if (vs.length < 3 && mantissas.length > 1) vs = ticks(10 ** y0, 10 ** y1, 7);
  return labelled(vs).map(([v, text]) => [Math.log10(v), text]);
}

// Whether a log y axis fits: some finite values, none of them zero or negative.
export const allPositive = (values) => values.some(Number.isFinite)
  && values.every((v) => !Number.isFinite(v) || v > 0);

// ticks at whole numbers within [lo, hi]: every one when few, else ``ticks``' that are whole
function integerTicks(lo, hi) {
  const whole = ticks(lo, hi, 7).filter(Number.isInteger);
  if (whole.length >= 2) return whole;
  const out = [];
  for (let t = Math.ceil(lo); t <= Math.floor(hi) && out.length < 8; t++) out.push(t);
  return out.length ? out : [Math.round(lo)];
}

// text cut with an ellipsis to fit ``room`` pixels in the context's font
function fitted(ctx, text, room) {
  if (ctx.measureText(text).width <= room) return text;
  let n = text.length;
  while (n > 1 && ctx.measureText(`${text.slice(0, n)}…`).width > room) n--;
  return `${text.slice(0, n)}…`;
}

// xs: (n,) shared abscissa; series: [{name, label?, values, colour, xs?}], where a series' own
// xs (a phase portrait: q̇ against q) replaces the shared one and the x range spans them all;
// a series' dash ([on, off] pixels) draws it dashed, legend: false leaves it out of the
// legend (a bundle of trajectories lists one entry for all); bands: [{from, to, fill, name}] shaded
// behind the lines (legend entries once per name); markers: a dot per sample; minSpan: the x
// range drawn from a single sample on; integerX: ticks at whole x only (iterations, updates).
// A series' breaks: the samples its line starts afresh at, not joined to the one before (the
// state just after a strike, which Δ moved).
export function drawLines(canvas, xs, series, {
  title = "", xTitle = "", yTitle = "", bands = [], logY = false, markers = false, minSpan = 1,
  integerX = false,
} = {}) {
  const ctx = canvas.getContext("2d");
  const { width, height } = canvas;
  ctx.clearRect(0, 0, width, height);
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, width, height);

  const value = logY ? (v) => (v > 0 ? Math.log10(v) : NaN) : (v) => v;
  const xsOf = (s) => s.xs || xs;
  let x0, x1;
  if (series.some((s) => s.xs)) {
    [x0, x1] = range(series.map((s) => ({ values: xsOf(s) })), (v) => v);
  } else {
    const finiteXs = xs.filter(Number.isFinite);
    x0 = finiteXs.length ? finiteXs[0] : 0;
    x1 = finiteXs.length ? finiteXs[finiteXs.length - 1] : x0;
    if (!(x1 > x0)) x1 = x0 + minSpan;        // one sample: the axis starts at its time
  }
  const [y0, y1] = range(series, value);
  const yLabels = yTicks(y0, y1, logY);
  const listed = series.filter((one) => one.legend !== false);     // a bundle lists one
  ctx.font = "12px system-ui, sans-serif";
  const widest = Math.max(0, ...yLabels.map(([, text]) => ctx.measureText(text).width));
  const named = Math.max(0, ...listed.map((s) => ctx.measureText(s.label || s.name).width),
    ...bands.map((b) => ctx.measureText(b.name || "").width));
  const left = Math.max(MARGIN.left, Math.ceil(widest) + 36);    // ticks, then the y title
  const right = Math.round(Math.min(Math.max(MARGIN.right, named + 50), LEGEND_MAX * width));
  const pw = width - left - right, ph = height - MARGIN.top - MARGIN.bottom;
  const px = (x) => left + ((x - x0) / (x1 - x0)) * pw;
  const py = (v) => MARGIN.top + ph - ((v - y0) / (y1 - y0)) * ph;

  for (const b of bands) {
    if (!b.fill) continue;
    ctx.fillStyle = b.fill;
    ctx.fillRect(px(b.from), MARGIN.top, Math.max(px(b.to) - px(b.from), 1), ph);
  }

  ctx.font = "12px system-ui, sans-serif";
  ctx.fillStyle = "#222";
  ctx.strokeStyle = "#e3e7ee";
  ctx.lineWidth = 1;
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  const xTicks = labelled(integerX ? integerTicks(x0, x1) : ticks(x0, x1, 7));
  for (const [t, text] of xTicks) {
    const x = Math.round(px(t)) + 0.5;
    ctx.beginPath(); ctx.moveTo(x, MARGIN.top); ctx.lineTo(x, MARGIN.top + ph); ctx.stroke();
    ctx.fillRect(x - 0.5, MARGIN.top + ph, 1, 5);
    ctx.fillText(text, x, MARGIN.top + ph + 7);
  }
  ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  for (const [v, text] of yLabels) {
    const y = Math.round(py(v)) + 0.5;
    ctx.beginPath(); ctx.moveTo(left, y); ctx.lineTo(left + pw, y); ctx.stroke();
    ctx.fillRect(left - 5, y - 0.5, 5, 1);
    ctx.fillText(text, left - 8, y);
  }

  // each series' points in pixels (null where a value is missing: not finite) and whether a
  // line joins point i to the one before: not across a missing value nor at a break
  const layouts = series.map((s) => {
    const sx = xsOf(s);
    const at = sx.map((x, i) => {
      const v = value(s.values[i]);
      return Number.isFinite(x) && Number.isFinite(v) ? [px(x), py(v)] : null;
    });
    const breaks = new Set(s.breaks || []);
    return { at, joined: at.map((p, i) => Boolean(p && at[i - 1] && !breaks.has(i))) };
  });
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, MARGIN.top, pw, ph);
  ctx.clip();
  ctx.lineWidth = 2;
  ctx.lineJoin = "round";
  series.forEach((s, k) => {
    const { at, joined } = layouts[k];
    ctx.strokeStyle = s.colour;
    ctx.setLineDash(s.dash || []);
    ctx.beginPath();
    at.forEach((p, i) => { if (p) (joined[i] ? ctx.lineTo(...p) : ctx.moveTo(...p)); });
    ctx.stroke();
  });
  ctx.restore();
  ctx.setLineDash([]);
  ctx.strokeStyle = "#333";
  ctx.lineWidth = 1;
  ctx.strokeRect(left + 0.5, MARGIN.top + 0.5, pw, ph);
  // a dot per sample with markers, and for a sample no line reaches (a walk of one sample, a
  // point between two gaps), over the frame: one on the plot's edge (a walk's first sample,
  // its only one) is drawn whole
  series.forEach((s, k) => {
    const { at, joined } = layouts[k];
    ctx.fillStyle = s.colour;
    at.forEach((p, i) => {
      if (p && (markers || (!joined[i] && !joined[i + 1]))) ctx.fillRect(p[0] - 2.5, p[1] - 2.5, 5, 5);
    });
  });

  ctx.fillStyle = "#222";
  ctx.font = "13px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "bottom";
  ctx.fillText(xTitle, left + pw / 2, height - 4);
  if (title) {
    ctx.textBaseline = "top";
    ctx.fillText(title, left + pw / 2, 5);
  }
  ctx.save();            // the y title left of the widest tick label, as far as the edge allows
  ctx.translate(Math.max(8, Math.min(14, left - 8 - widest - 10)), MARGIN.top + ph / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = "middle";
  ctx.fillText(logY ? `${yTitle} (log)` : yTitle, 0, 0);
  ctx.restore();

  // legend: a line per series, then a swatch per kind of band
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = "left";
  ctx.textBaseline = "middle";
  const lx = left + pw + 14;
  let ly = MARGIN.top + 8;
  const room = width - lx - 28 - 4;
  for (const s of listed) {
    const colours = s.swatch || [s.colour];   // a bundle's swatch: the colours its lines cycle through
    const part = 22 / colours.length;
    ctx.lineWidth = 3;
    ctx.setLineDash(s.dash || []);
    colours.forEach((colour, i) => {
      ctx.strokeStyle = colour;
      ctx.beginPath(); ctx.moveTo(lx + i * part, ly); ctx.lineTo(lx + (i + 1) * part, ly); ctx.stroke();
    });
    ctx.setLineDash([]);
    ctx.lineWidth = 1;
    ctx.fillStyle = "#222";
    ctx.fillText(fitted(ctx, s.label || s.name, room), lx + 28, ly);
    ly += 18;
  }
  ly += 6;
  const seen = new Set();
  for (const b of [...bands].sort((a, c) => (a.order || 0) - (c.order || 0))) {
    if (seen.has(b.name)) continue;
    seen.add(b.name);
    ctx.fillStyle = b.fill || "#fff";
    ctx.fillRect(lx, ly - 6, 22, 12);
    ctx.strokeStyle = "#bbb";
    ctx.strokeRect(lx + 0.5, ly - 5.5, 21, 11);
    ctx.fillStyle = "#222";
    ctx.fillText(fitted(ctx, b.name, room), lx + 28, ly);
    ly += 18;
  }

  canvas.dataset.series = series.map((s) => s.name).join(",");
  canvas.dataset.colours = series.map((s) => s.colour).join(",");
  canvas.dataset.legendColours = listed.map((s) => (s.swatch || [s.colour]).join("|")).join(",");
  canvas.dataset.points = String(xs.length);
  // per series, the runs of joined points drawn (a lone point is one)
  canvas.dataset.pieces = layouts.map(({ at, joined }) => at.filter((p, i) => p && !joined[i]).length).join(",");
  canvas.dataset.xRange = `${x0},${x1}`;
  canvas.dataset.yRange = logY ? `${10 ** y0},${10 ** y1}` : `${y0},${y1}`;
  canvas.dataset.xLabel = xTitle;
  canvas.dataset.yLabel = yTitle;
  canvas.dataset.logY = String(logY);
  canvas.dataset.xTicks = xTicks.map(([t]) => t).join(",");
  canvas.dataset.plotBox = `${left},${MARGIN.top},${pw},${ph}`;     // for the browser tests
}
