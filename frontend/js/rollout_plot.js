// Rollout tables of a finished job as line plots against time: the body's z, x_dot, z_dot on
// one chart and the leg forces on another, the background shaded by the contact phase.
// A rollout table is an (n, k) artifact whose "column" axis labels include "time".

import { getArtifactJson } from "./api.js";
import { formatTick } from "./heatmap.js";
import { COLOURS, drawLines } from "./line_plot.js";

export const CHARTS = [
  { testid: "rollout-states-canvas", columns: ["z", "x_dot", "z_dot"], yTitle: "z [m] · x_dot, z_dot [m/s]", title: "body state" },
  { testid: "rollout-forces-canvas", columns: ["force_0", "force_1"], yTitle: "leg force [N]", title: "leg forces" },
];
const UNITS = { time: "s", x: "m", z: "m", x_dot: "m/s", z_dot: "m/s", force_0: "N", force_1: "N", foot_0: "m", foot_1: "m" };
const PHASES = [ // phase column: 0 flight, 1 single, 2 double support
  { name: "flight", fill: null }, // left white
  { name: "single support", fill: "rgb(236, 242, 252)" },
  { name: "double support", fill: "rgb(253, 241, 228)" },
];

const columnAxis = (artifact) => (artifact.axes || []).find((a) => a.name === "column");

// A ragged array (a motion library's trajectories end to end, split by attrs.offsets) is
// no rollout: drawn as one it would retrace from each trajectory's end to the next's start.
export function isRollout(artifact) {
  const axis = columnAxis(artifact);
  return Boolean(axis && Array.isArray(axis.labels) && axis.labels.includes("time")
    && (artifact.shape || []).length === 2 && !(artifact.attrs && artifact.attrs.offsets));
}

export const withUnit = (name) => (UNITS[name] ? `${name} [${UNITS[name]}]` : name);

// One band per run of samples in the same phase.
export function phaseBands(time, phase) {
  const bands = [];
  let start = 0;
  for (let i = 1; i <= time.length; i++) {
    if (i < time.length && phase[i] === phase[start]) continue;
    const p = PHASES[phase[start]];
    const end = Math.min(i, time.length - 1);
    if (p && Number.isFinite(time[start]) && Number.isFinite(time[end])) {
      bands.push({ from: time[start], to: time[end], fill: p.fill, name: p.name, order: phase[start] });
    }
    start = i;
  }
  return bands;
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
        if (values) series.push({ name: c, label: withUnit(c), values, colour: COLOURS[i % COLOURS.length] });
        else missing.push(c);
      });
      drawLines(canvas, time, series, { ...chart, xTitle: withUnit("time"), bands: phase ? phaseBands(time, phase) : [] });
      canvas.dataset.artifact = name;
    }
    const reached = table.attrs && table.attrs.reached_at_s;
    message.textContent = (missing.length ? `no column(s) ${missing.join(", ")}. ` : "")
      + (reached === undefined ? "" : reached === null ? "target not reached" : `target reached at ${formatTick(reached)} s`);
  }
}
