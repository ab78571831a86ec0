// Trajectory tables and cost curves of a finished job (a ddp job, or a recipe that stores the
// same arrays under prefixes) as line plots. A trajectory table is a 2-D artifact whose first
// axis is "step" and whose second axis has labels: one line per label, against time when the
// job's dt is known, else against step. There is one chart per second-axis name (state,
// control, disturbance, …), each with a selector over the tables of that kind. A cost curve is
// a 1-D artifact along an "iteration" axis, drawn on a log scale when it stays positive.

import { ArtifactChart } from "./artifact_chart.js";
import { allPositive, COLOURS, drawLines } from "./line_plot.js";

const KNOWN = ["state", "control", "disturbance"]; // chart order; other kinds follow
const TITLES = { state: "states", control: "controls (torques)", disturbance: "disturbances" };

const axes = (artifact) => artifact.axes || [];

export function isTrajectory(artifact) {
  const [step, columns] = axes(artifact);
  return (artifact.shape || []).length === 2 && axes(artifact).length === 2 && step.name === "step"
    && Array.isArray(columns.labels) && columns.labels.length === artifact.shape[1];
}

export function isCostCurve(artifact) {
  return (artifact.shape || []).length === 1 && axes(artifact).length === 1
    && axes(artifact)[0].name === "iteration";
}

// The plain trajectory (x, ddp_u, walk_minimax_states) before the value gradient (value_x).
const rank = (artifact) => (artifact.name.includes("value") ? 1 : 0);

const nullToNaN = (v) => (v === null ? NaN : v);
const withUnit = (name, unit) => (unit ? `${name} [${unit}]` : name);

// The table's own dt attribute, else the job's (a ddp spec's dt, or a recipe's dt parameter).
function timeStep(job, table) {
  const candidates = [table.attrs && table.attrs.dt, job.spec && job.spec.dt,
    job.spec && job.spec.params && job.spec.params.dt];
  return candidates.find((dt) => Number.isFinite(dt) && dt > 0) || null;
}

function drawTrajectory(job, canvas, table) {
  const [, columns] = table.axes;
  const dt = timeStep(job, table);
  const xs = table.data.map((_, i) => (dt ? i * dt : i));
  const series = columns.labels.map((label, k) => ({
    name: label,
    label: withUnit(label, columns.units && columns.units[k]),
    values: table.data.map((row) => nullToNaN(row[k])),
    colour: COLOURS[k % COLOURS.length],
  }));
  drawLines(canvas, xs, series, {
    title: table.name, xTitle: dt ? "time [s]" : "step", yTitle: withUnit(columns.name, columns.unit),
  });
  return dt ? `${table.data.length} steps of ${dt} s` : `${table.data.length} steps (no dt known)`;
}

function drawCosts(canvas, table) {
  const values = table.data.map(nullToNaN);
  const logY = allPositive(values);
  drawLines(canvas, values.map((_, i) => i), [{ name: "cost", values, colour: COLOURS[0] }], {
    title: table.name, xTitle: "iteration", yTitle: "cost", logY, markers: values.length <= 60,
  });
  const first = values[0], last = values[values.length - 1];
  return `${values.length} values · ${Number(first.toPrecision(4))} → ${Number(last.toPrecision(4))}`;
}

export class TrajectoryView {
  constructor(root) {
    this.root = root;
    this.charts = [];
  }

  clear() {
    this.root.hidden = true;
    this.charts.forEach((c) => c.discard());
    this.charts = [];
  }

  load(job, artifacts) {
    this.clear();
    const groups = new Map();
    for (const a of artifacts.filter(isTrajectory)) {
      const kind = axes(a)[1].name;
      if (!groups.has(kind)) groups.set(kind, []);
      groups.get(kind).push(a);
    }
    const order = (kind) => (KNOWN.includes(kind) ? KNOWN.indexOf(kind) : KNOWN.length);
    const kinds = [...groups.keys()].sort((a, b) => order(a) - order(b));
    for (const kind of kinds) {
      const tables = groups.get(kind).sort((a, b) => rank(a) - rank(b));
      const chart = new ArtifactChart(kind, TITLES[kind] || kind, {
        describe: (a) => `${a.name} (${a.shape[0]} × ${a.shape[1]})`,
        draw: (canvas, table) => drawTrajectory(job, canvas, table),
      });
      this.charts.push(chart);
      chart.load(job.id, tables);
    }
    const costs = artifacts.filter(isCostCurve);
    if (costs.length) {
      const chart = new ArtifactChart("cost", "cost per iteration", {
        height: 240, describe: (a) => `${a.name} (${a.shape[0]} values)`, draw: drawCosts,
      });
      this.charts.push(chart);
      chart.load(job.id, costs);
    }
    if (!this.charts.length) return;
    this.root.querySelector("[data-testid=trajectory-charts]").replaceChildren(...this.charts.map((c) => c.root));
    this.root.hidden = false;
  }
}
