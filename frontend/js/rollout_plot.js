// Rollout tables of a finished job as line plots against time: the body's z, x_dot, z_dot on
// one chart and the leg forces on another, the background shaded by the contact phase.
// A rollout table is an (n, k) artifact whose "column" axis labels include "time".

import { getArtifactJson } from "./api.js";
import { formatTick, ticks } from "./heatmap.js";

const CHARTS = [
  { testid: "rollout-states-canvas", columns: ["z", "x_dot", "z_dot"], yTitle: "z [m] · x_dot, z_dot [m/s]", title: "body state" },
  { testid: "rollout-forces-canvas", columns: ["force_0", "force_1"], yTitle: "leg force [N]", title: "leg forces" },
];
const UNITS = { time: "s", x: "m", z: "m", x_dot: "m/s", z_dot: "m/s", force_0: "N", force_1: "N", foot_0: "m", foot_1: "m" };
const COLOURS = ["#2e6bd8", "#d8572e", "#1a8a4a"];
const PHASES = [ // phase column: 0 flight, 1 single, 2 double support
  { name: "flight", fill: null }, // left white
  { name: "single support", fill: "rgb(236, 242, 252)" },
  { name: "double support", fill: "rgb(253, 241, 228)" },
];
const MARGIN = { left: 64, right: 150, top: 26, bottom: 44 };

const columnAxis = (artifact) => (artifact.axes || []).find((a) => a.name === "column");

export function isRollout(artifact) {
  const axis = columnAxis(artifact);
  return Boolean(axis && Array.isArray(axis.labels) && axis.labels.includes("time")
    && (artifact.shape || []).length === 2);
}

const withUnit = (name) => (UNITS[name] ? `${name} [${UNITS[name]}]` : name);

function range(series) {
  let lo = Infinity, hi = -Infinity;
  for (const s of series) for (const v of s.values) {
    if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  }
  if (!(lo <= hi)) return [0, 1];
  if (hi - lo < 1e-12) return [lo - 1, hi + 1];
  const pad = (hi - lo) * 0.05;
  return [lo - pad, hi + pad];
}

// time: (n,) seconds; series: [{name, values, colour}]; phase: (n,) 0/1/2 or null.
export function drawLines(canvas, time, series, phase, { title = "", yTitle = "" } = {}) {
  const ctx = canvas.getContext("2d");
  const { width, height } = canvas;
  const pw = width - MARGIN.left - MARGIN.right, ph = height - MARGIN.top - MARGIN.bottom;
  ctx.clearRect(0, 0, width, height);
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, width, height);

  const finiteTimes = time.filter(Number.isFinite);
  const t0 = finiteTimes.length ? finiteTimes[0] : 0;
  const t1 = finiteTimes.length > 1 && finiteTimes[finiteTimes.length - 1] > t0 ? finiteTimes[finiteTimes.length - 1] : t0 + 1;
  const [y0, y1] = range(series);
  const px = (t) => MARGIN.left + ((t - t0) / (t1 - t0)) * pw;
  const py = (v) => MARGIN.top + ph - ((v - y0) / (y1 - y0)) * ph;

  // Phase shading: one rectangle per run of samples in the same phase.
  const shown = new Set();
  if (phase) {
    let start = 0;
    for (let i = 1; i <= time.length; i++) {
      if (i < time.length && phase[i] === phase[start]) continue;
      const p = PHASES[phase[start]];
      const end = Math.min(i, time.length - 1);
      if (p && Number.isFinite(time[start]) && Number.isFinite(time[end])) {
        shown.add(phase[start]);
        if (p.fill) {
          ctx.fillStyle = p.fill;
          ctx.fillRect(px(time[start]), MARGIN.top, Math.max(px(time[end]) - px(time[start]), 1), ph);
        }
      }
      start = i;
    }
  }

  // grid lines and ticks
  ctx.font = "12px system-ui, sans-serif";
  ctx.fillStyle = "#222";
  ctx.strokeStyle = "#e3e7ee";
  ctx.lineWidth = 1;
  ctx.textAlign = "center";
  ctx.textBaseline = "top";
  for (const t of ticks(t0, t1, 7)) {
    const x = Math.round(px(t)) + 0.5;
    ctx.beginPath(); ctx.moveTo(x, MARGIN.top); ctx.lineTo(x, MARGIN.top + ph); ctx.stroke();
    ctx.fillRect(x - 0.5, MARGIN.top + ph, 1, 5);
    ctx.fillText(formatTick(t), x, MARGIN.top + ph + 7);
  }
  ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  for (const v of ticks(y0, y1, 6)) {
    const y = Math.round(py(v)) + 0.5;
    ctx.beginPath(); ctx.moveTo(MARGIN.left, y); ctx.lineTo(MARGIN.left + pw, y); ctx.stroke();
    ctx.fillRect(MARGIN.left - 5, y - 0.5, 5, 1);
    ctx.fillText(formatTick(v), MARGIN.left - 8, y);
  }

  // the lines, broken where a value is missing (null: not finite)
  ctx.save();
  ctx.beginPath();
  ctx.rect(MARGIN.left, MARGIN.top, pw, ph);
  ctx.clip();
  ctx.lineWidth = 2;
  ctx.lineJoin = "round";
  for (const s of series) {
    ctx.strokeStyle = s.colour;
    ctx.beginPath();
    let pen = false;
    for (let i = 0; i < time.length; i++) {
      const v = s.values[i];
      if (!Number.isFinite(v) || !Number.isFinite(time[i])) { pen = false; continue; }
      if (pen) ctx.lineTo(px(time[i]), py(v));
      else ctx.moveTo(px(time[i]), py(v));
      pen = true;
    }
    ctx.stroke();
  }
  ctx.restore();
  ctx.strokeStyle = "#333";
  ctx.lineWidth = 1;
  ctx.strokeRect(MARGIN.left + 0.5, MARGIN.top + 0.5, pw, ph);

  // titles
  ctx.fillStyle = "#222";
  ctx.font = "13px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "bottom";
  ctx.fillText(withUnit("time"), MARGIN.left + pw / 2, height - 4);
  if (title) {
    ctx.textBaseline = "top";
    ctx.fillText(title, MARGIN.left + pw / 2, 5);
  }
  ctx.save();
  ctx.translate(14, MARGIN.top + ph / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = "middle";
  ctx.fillText(yTitle, 0, 0);
  ctx.restore();

  // legend: a line per series, then a swatch per phase the background shows
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = "left";
  ctx.textBaseline = "middle";
  const lx = MARGIN.left + pw + 14;
  let ly = MARGIN.top + 8;
  for (const s of series) {
    ctx.fillStyle = s.colour;
    ctx.fillRect(lx, ly - 1, 22, 3);
    ctx.fillStyle = "#222";
    ctx.fillText(withUnit(s.name), lx + 28, ly);
    ly += 18;
  }
  ly += 6;
  for (const k of [...shown].sort()) {
    ctx.fillStyle = PHASES[k].fill || "#fff";
    ctx.fillRect(lx, ly - 6, 22, 12);
    ctx.strokeStyle = "#bbb";
    ctx.strokeRect(lx + 0.5, ly - 5.5, 21, 11);
    ctx.fillStyle = "#222";
    ctx.fillText(PHASES[k].name, lx + 28, ly);
    ly += 18;
  }

  canvas.dataset.series = series.map((s) => s.name).join(",");
  canvas.dataset.colours = series.map((s) => s.colour).join(",");
  canvas.dataset.points = String(time.length);
  canvas.dataset.xRange = `${t0},${t1}`;
  canvas.dataset.yRange = `${y0},${y1}`;
}

export class RolloutView {
  constructor(root) {
    this.root = root;
    this.q = (id) => root.querySelector(`[data-testid=${id}]`);
    this.q("rollout-artifact").addEventListener("change", () => this.draw());
    this.generation = 0;
  }

  clear() {
    this.root.hidden = true;
    this.jobId = null;
    this.generation++;
  }

  load(jobId, artifacts) {
    this.artifacts = artifacts.filter(isRollout);
    if (!this.artifacts.length) return this.clear();
    this.jobId = jobId;
    this.root.hidden = false;
    this.q("rollout-artifact").replaceChildren(...this.artifacts.map((a) => {
      const o = document.createElement("option");
      o.value = a.name;
      o.textContent = `${a.name} (${a.shape[0]} samples)`;
      return o;
    }));
    return this.draw();
  }

  async draw() {
    const name = this.q("rollout-artifact").value;
    const generation = ++this.generation;
    const message = this.q("rollout-message");
    message.textContent = "loading…";
    let table;
    try {
      table = await getArtifactJson(this.jobId, name);
    } catch (e) {
      if (generation === this.generation) message.textContent = e.message;
      return;
    }
    if (generation !== this.generation) return; // another job or artifact was chosen meanwhile
    const labels = columnAxis(table).labels;
    const column = (label) => {
      const k = labels.indexOf(label);
      return k < 0 ? null : table.data.map((row) => (row[k] === null ? NaN : row[k]));
    };
    const time = column("time");
    const phase = column("phase");
    const missing = [];
    for (const chart of CHARTS) {
      const canvas = this.q(chart.testid);
      const series = [];
      chart.columns.forEach((c, i) => {
        const values = column(c);
        if (values) series.push({ name: c, values, colour: COLOURS[i % COLOURS.length] });
        else missing.push(c);
      });
      drawLines(canvas, time, series, phase, chart);
      canvas.dataset.artifact = name;
    }
    const reached = table.attrs && table.attrs.reached_at_s;
    message.textContent = (missing.length ? `no column(s) ${missing.join(", ")}. ` : "")
      + (reached === undefined ? "" : reached === null ? "target not reached" : `target reached at ${formatTick(reached)} s`);
  }
}
