// Trajectory tables and cost curves of a finished job (a ddp job, or a recipe that stores the
// same arrays under prefixes) as line plots. A trajectory table is a 2-D artifact whose first
// axis is "step" and whose second axis has labels: one line per label, against time when the
// job's dt is known, else against step. There is one chart per second-axis name (state,
// control, disturbance, …), each with a selector over the tables of that kind. A cost curve is
// a 1-D artifact along an "iteration" axis (a pi2 job's learning curve and ρ: "update"), drawn
// on a log scale when it stays positive. A profile is a 1-D artifact along "step" (a minimax
// design's weight_raise, the ν_i of G_i = G + ν_i I), drawn against time like a trajectory's
// lines. A RABBIT walking job's (pi2, anjidani2017) state tables are also drawn as
// phase portraits, q̇ against q, one chart per joint whose labels pair up as q and q_dot
// (Anjidani et al. 2017, Fig. 8), the line broken at each strike of the walk (its impacts
// table's samples). Bundles of trajectories (stilman2005_pendulum's rollouts)
// are bundle_plot.js's.

import { getArtifactJson } from "./api.js";
import { ArtifactChart } from "./artifact_chart.js";
import { bundleCharts } from "./bundle_plot.js";
import { el } from "./dom.js";
import { axisPoints, fourDigits, isGridAxis } from "./heatmap.js";
import { allPositive, COLOURS, drawLines, nullToNaN, withUnit } from "./line_plot.js";

// chart order, other kinds follow ("joint": a pi2 job's torques stored before 2026-12-25)
const KNOWN = ["state", "control", "torque", "joint", "disturbance", "force"];
const TITLES = { state: "states", control: "controls (torques)", disturbance: "disturbances",
  joint: "joint torques", force: "contact forces", value_gradient: "value gradient V_x" };
const CURVE_AXES = ["iteration", "update"];
// the y title of a table that is a quantity along the states, not the states themselves
const QUANTITY_TITLES = { value_gradient: "V_x = ∂V/∂x" };
// jobs whose state tables are RABBIT walks: pi2 jobs and the recipe that runs them
const walksRabbit = (job) => job.kind === "pi2"
  || (job.kind === "experiment" && (job.spec || {}).name === "anjidani2017");

const axes = (artifact) => artifact.axes || [];

export function isTrajectory(artifact) {
  const [step, columns] = axes(artifact);
  return (artifact.shape || []).length === 2 && axes(artifact).length === 2 && step.name === "step"
    && Array.isArray(columns.labels) && columns.labels.length === artifact.shape[1];
}

export function isProfile(artifact) {
  return (artifact.shape || []).length === 1 && axes(artifact).length === 1
    && axes(artifact)[0].name === "step";
}

// An array over one grid axis (Fig. 3.4's landing angles against apex height), or over one
// grid axis and labelled columns (a 1-D dp job's policy, a column per action).
export function isGridCurve(artifact) {
  const [along, columns] = axes(artifact);
  const shape = artifact.shape || [];
  if (!along || !isGridAxis(along) || shape.length !== axes(artifact).length) return false;
  return shape.length === 1 || (shape.length === 2 && !isGridAxis(columns)
    && Array.isArray(columns.labels) && columns.labels.length === shape[1]);
}

// A grid curve's lines: the array itself, or one per column ("policy u [N*m]").
function gridCurveLines(table) {
  const columns = table.axes[1];
  if (!columns) return [{ name: table.name, values: table.data.map(nullToNaN) }];
  return columns.labels.map((label, k) => ({
    name: withUnit(`${table.name} ${label}`, (columns.units || [])[k] || columns.unit),
    values: table.data.map((row) => nullToNaN(row[k])),
  }));
}

export function isCostCurve(artifact) {
  return (artifact.shape || []).length === 1 && axes(artifact).length === 1
    && CURVE_AXES.includes(axes(artifact)[0].name);
}

// The joints of a state table that has both q and q_dot columns: [{joint, q, qdot}] (indices).
export function phasePairs(artifact) {
  const labels = isTrajectory(artifact) ? axes(artifact)[1].labels : [];
  return labels.flatMap((label, q) => {
    const qdot = labels.indexOf(`${label}_dot`);
    return qdot >= 0 ? [{ joint: label, q, qdot }] : [];
  });
}

// Costs (costs, learning_curve) before other curves along the same axis (rho).
const curveRank = (artifact) => (/cost|curve/.test(artifact.name) ? 0 : 1);

// The plain designs (x, ddp_u, minimax_w) before those on the learned model (minimax_learned_w).
const rank = (artifact) => (artifact.name.includes("learned") ? 1 : 0);

// The table's own dt attribute, else the job's (a ddp spec's dt, or a recipe's dt parameter).
function timeStep(job, table) {
  const candidates = [table.attrs && table.attrs.dt, job.spec && job.spec.dt,
    job.spec && job.spec.params && job.spec.params.dt];
  return candidates.find((dt) => Number.isFinite(dt) && dt > 0) || null;
}

// A column's colour and dash: a rate (q1_dot) takes its angle's colour, dashed, so ten
// states need five colours; other columns take the palette in turn, dashed past its end.
export function columnStyles(labels) {
  const base = labels.map((label) => (label.endsWith("_dot") ? labels.indexOf(label.slice(0, -4)) : -1));
  const own = [];
  labels.forEach((_, k) => { if (base[k] < 0) own.push(k); });
  const colourOf = (k) => COLOURS[own.indexOf(k) % COLOURS.length];
  return labels.map((_, k) => {
    if (base[k] >= 0) return { colour: colourOf(base[k]), dash: [6, 4] };
    return { colour: colourOf(k), dash: own.indexOf(k) >= COLOURS.length ? [2, 3] : [] };
  });
}

// How the walk a table belongs to ended, from the job's summary: a pi2 job's test walk
// (test_*) or a recipe's gait's (G1_test_*).
// "1 strike", "3 strikes"
const counted = (n, word) => `${n} ${word}${n === 1 ? "" : "s"}`;

function walkEnd(job, table) {
  const match = /^(?:(G\d+)_)?test_/.exec(table.name);
  const result = job.result || {};
  const walk = !match ? null : match[1] ? (result.gaits || {})[match[1]] : result.test;
  if (!walk || !walk.outcome) return "";
  const strikes = counted(walk.steps_walked, "strike");
  return walk.outcome === "ran" ? ` · test walk: ${strikes}`
    : ` · test walk ended after ${strikes}: ${walk.outcome}`;
}

// the unit every column shares ("force [N]"), else none (a state table's rad and rad/s)
const commonUnit = (units) => (units && units.length && units.every((u) => u === units[0]) ? units[0] : "");

function drawTrajectory(job, canvas, table) {
  const [, columns] = table.axes;
  const dt = timeStep(job, table);
  const xs = table.data.map((_, i) => (dt ? i * dt : i));
  const styles = columnStyles(columns.labels);
  const series = columns.labels.map((label, k) => ({
    name: label,
    label: withUnit(label, columns.units && columns.units[k]),
    values: table.data.map((row) => nullToNaN(row[k])),
    ...styles[k],
  }));
  const quantity = QUANTITY_TITLES[(table.attrs || {}).quantity];
  drawLines(canvas, xs, series, {
    title: table.name, xTitle: dt ? "time [s]" : "step",
    yTitle: quantity || withUnit(columns.name, columns.unit || commonUnit(columns.units)),
    markers: table.data.length <= 60, minSpan: dt || 1,
  });
  const rows = table.data.length;
  const steps = counted(rows, "step");
  return (dt ? `${steps} of ${dt} s` : `${steps} (no dt known)`) + walkEnd(job, table);
}

function drawProfile(job, canvas, table) {
  const dt = timeStep(job, table);
  const values = table.data.map(nullToNaN);
  drawLines(canvas, values.map((_, i) => (dt ? i * dt : i)),
    [{ name: table.name, values, colour: COLOURS[0] }],
    { title: table.name, xTitle: dt ? "time [s]" : "step", yTitle: table.name });
  const finite = values.filter(Number.isFinite);
  const largest = finite.length ? fourDigits(Math.max(...finite)) : "none finite";
  return `${values.length} steps · largest ${largest}`;
}

function drawCosts(canvas, table) {
  const values = table.data.map(nullToNaN);
  const logY = allPositive(values);
  const name = curveRank(table) === 0 ? "cost" : table.name;
  const first = (table.attrs && table.attrs.first_update) || 0;   // ρ of update 1 is its first
  drawLines(canvas, values.map((_, i) => i + first), [{ name, values, colour: COLOURS[0] }], {
    title: table.name, xTitle: table.axes[0].name, yTitle: name, logY, markers: values.length <= 60,
    integerX: true,
  });
  const head = values[0], last = values[values.length - 1];
  return `${values.length} values · ${fourDigits(head)} → ${fourDigits(last)}`;
}

// A walk's state table with its strikes: the samples whose interval holds one (the impacts
// table's "sample" column; states "X_states", impacts "X_impacts"), none where the job has no
// such table.
async function readWalk(jobId, name, names) {
  const impacts = name.replace(/states$/, "impacts");
  const [table, strikes] = await Promise.all([getArtifactJson(jobId, name),
    impacts !== name && names.has(impacts) ? getArtifactJson(jobId, impacts) : null]);
  const column = strikes ? strikes.axes[1].labels.indexOf("sample") : -1;
  return { ...table, strikes: column < 0 ? [] : strikes.data.map((row) => row[column]) };
}

// q̇ against q, the line lifted across each strike: Δ jumps from the state before it (at its
// sample) to the one after (the next sample), which no motion joins.
function drawPhase(canvas, table, joint, colour) {
  const { q, qdot } = phasePairs(table).find((p) => p.joint === joint);
  const [, columns] = table.axes;
  const unit = (k) => columns.units && columns.units[k];
  const xs = table.data.map((row) => nullToNaN(row[q]));
  drawLines(canvas, xs, [{ name: joint, label: `${joint}_dot vs ${joint}`, xs,
    values: table.data.map((row) => nullToNaN(row[qdot])), colour,
    breaks: table.strikes.map((sample) => sample + 1) }], {
    title: `${table.name}: ${joint}`, xTitle: withUnit(joint, unit(q)),
    yTitle: withUnit(columns.labels[qdot], unit(qdot)), markers: table.data.length <= 60,
  });
  const n = table.data.length, m = table.strikes.length;
  return `${counted(n, "sample")} · ${counted(m, "strike")}`;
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
      const kind = (a.attrs && a.attrs.quantity) || axes(a)[1].name;   // V_x lists states too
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
    if (walksRabbit(job)) this.loadPhasePortraits(job, groups.get("state") || [], artifacts);
    const profiles = artifacts.filter(isProfile);
    if (profiles.length) {
      const chart = new ArtifactChart("profile", "per-step profiles", {
        height: 240, describe: (a) => `${a.name} (${a.shape[0]} steps)`,
        draw: (canvas, table) => drawProfile(job, canvas, table),
      });
      this.charts.push(chart);
      chart.load(job.id, profiles);
    }
    const costs = artifacts.filter(isCostCurve).sort((a, b) => curveRank(a) - curveRank(b));
    if (costs.length) {
      const names = costs.map((a) => (curveRank(a) === 0 ? "cost" : a.name));
      const chart = new ArtifactChart("cost", `${[...new Set(names)].join(" and ")} per ${axes(costs[0])[0].name}`, {
        height: 240, describe: (a) => `${a.name} (${a.shape[0]} values)`, draw: drawCosts,
      });
      this.charts.push(chart);
      chart.load(job.id, costs);
    }
    this.loadGridCurves(job, artifacts.filter(isGridCurve));
    this.charts.push(...bundleCharts(job.id, artifacts));
    if (!this.charts.length) return;
    this.root.querySelector("[data-testid=trajectory-charts]").replaceChildren(...this.charts.map((c) => c.root));
    this.root.hidden = false;
  }

  // One chart per quantity (attrs.quantity, else the name) over a grid axis, every array of
  // it drawn together: a DP's landing angles next to the root finder's.
  loadGridCurves(job, curves) {
    const groups = new Map();
    for (const a of curves) {
      const key = `${(a.attrs && a.attrs.quantity) || a.name} along ${axes(a)[0].name}`;
      groups.set(key, [...(groups.get(key) || []), a]);
    }
    for (const [key, members] of groups) {
      const canvas = el("canvas", { testid: "chart-canvas", width: 900, height: 260 });
      const message = el("span", { testid: "chart-message", class: "hint" });
      const root = el("div", { testid: "artifact-chart", class: "chart", "data-group": key },
        el("div", { class: "controls" }, el("strong", {}, key), message), canvas);
      let live = true;
      this.charts.push({ root, discard: () => { live = false; root.remove(); } });
      Promise.all(members.map((a) => getArtifactJson(job.id, a.name))).then((tables) => {
        if (!live) return;
        const axis = tables[0].axes[0];
        const unit = members[0].attrs && members[0].attrs.unit;
        const lines = tables.flatMap(gridCurveLines);
        drawLines(canvas, axisPoints(axis), lines.map((line, k) => ({
          ...line, colour: COLOURS[k % COLOURS.length] })), {
          title: key, xTitle: withUnit(axis.name, axis.unit),
          yTitle: withUnit(members[0].attrs && members[0].attrs.quantity || members[0].name, unit),
          markers: axis.divisions <= 60 });
        canvas.dataset.artifact = members.map((a) => a.name).join(",");
        message.textContent = `${tables.length} array(s) · ${axis.divisions} points`;
      }).catch((e) => { if (live) message.textContent = e.message; });
    }
  }

  // One chart per joint over the state tables that hold it (the plain walk before others).
  loadPhasePortraits(job, tables, artifacts) {
    const names = new Set(artifacts.map((a) => a.name));
    const joints = [...new Set(tables.flatMap((a) => phasePairs(a).map((p) => p.joint)))];
    joints.forEach((joint, k) => {
      const holding = tables.filter((a) => phasePairs(a).some((p) => p.joint === joint));
      const chart = new ArtifactChart(`phase-${joint}`, `phase portrait ${joint}`, {
        width: 440, height: 300, describe: (a) => `${a.name} (${a.shape[0]} samples)`,
        read: (jobId, name) => readWalk(jobId, name, names),
        draw: (canvas, table) => drawPhase(canvas, table, joint, COLOURS[k % COLOURS.length]),
      });
      chart.root.classList.add("phase");
      this.charts.push(chart);
      chart.load(job.id, holding);
    });
  }
}
