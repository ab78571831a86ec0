// Bundles of trajectories: an artifact whose first axis is "trajectory" and whose second is a
// grid axis (time), e.g. stilman2005_pendulum's 64 rollouts. A 2-D bundle (trajectory × time:
// the energy) is drawn as one line per trajectory against time. A 3-D bundle (trajectory ×
// time × labelled column) is drawn as a phase portrait per column pair q, q_dot, every
// trajectory together, the angle wrapped onto the job's grid when its axis is periodic, so
// the rollouts can be seen settling on one orbit (Stilman et al. 2005, Fig. 2); columns
// without a rate are drawn against time.

import { ArtifactChart } from "./artifact_chart.js";
import { axisPoints, fourDigits, isGridAxis } from "./heatmap.js";
import { COLOURS, drawLines, nullToNaN, withUnit } from "./line_plot.js";

const axes = (artifact) => artifact.axes || [];

export function isBundle(artifact) {
  const [first, second, third] = axes(artifact);
  const rank = (artifact.shape || []).length;
  return (rank === 2 || rank === 3) && axes(artifact).length === rank && first.name === "trajectory"
    && isGridAxis(second) && (rank === 2 || Array.isArray(third.labels));
}

// The job's grid axis of this name (a value table's θ), if any: its unit, and whether it wraps.
function gridAxisNamed(artifacts, name) {
  return artifacts.flatMap(axes).find((a) => a.name === name && isGridAxis(a)) || null;
}

// The points (x, y) with x wrapped onto the axis's [lower, upper); a NaN point goes in where
// a wrap jumps, so no line crosses the plot.
function wrappedPoints(xs, ys, axis) {
  if (!axis) return { xs, values: ys };
  const period = axis.upper - axis.lower;
  const out = { xs: [], values: [] };
  xs.forEach((x, i) => {
    let w = axis.lower + ((((x - axis.lower) % period) + period) % period);
    if (axis.upper - w < 1e-6 * period) w = axis.lower;  // −π stored as float32 lies just below −π
    const last = out.xs[out.xs.length - 1];
    if (i && Math.abs(w - last) > period / 2) { out.xs.push(NaN); out.values.push(NaN); }
    out.xs.push(w);
    out.values.push(ys[i]);
  });
  return out;
}

const bundleSeries = (lines, pick) => lines.map((line, k) => ({
  name: `trajectory ${k}`, label: `${lines.length} trajectories`, legend: k === 0,
  swatch: COLOURS.slice(0, Math.min(lines.length, COLOURS.length)),
  colour: COLOURS[k % COLOURS.length], ...pick(line) }));

function drawOverTime(canvas, table, column) {
  const [, time, columns] = table.axes;
  const name = column === null ? table.name : columns.labels[column];
  const unit = column === null ? table.attrs && table.attrs.unit : columns.units && columns.units[column];
  const lines = table.data.map((rows) => rows.map((r) => nullToNaN(column === null ? r : r[column])));
  drawLines(canvas, axisPoints(time), bundleSeries(lines, (values) => ({ values })), {
    title: column === null ? table.name : `${table.name}: ${name}`,
    xTitle: withUnit(time.name, time.unit), yTitle: withUnit(name, unit) });
  return `${lines.length} trajectories · ${time.divisions} points each`;
}

// grid: the job's grid axes named like the two columns (null where there is none)
function drawPortrait(canvas, table, q, qdot, grid) {
  const [, , columns] = table.axes;
  const unit = (k, axis) => (columns.units && columns.units[k]) || (axis && axis.unit);
  const angle = grid.q && grid.q.periodic ? grid.q : null;
  const pairs = table.data.map((rows) => wrappedPoints(
    rows.map((r) => nullToNaN(r[q])), rows.map((r) => nullToNaN(r[qdot])), angle));
  drawLines(canvas, [], bundleSeries(pairs, (p) => p), {
    title: `${table.name}: ${columns.labels[qdot]} vs ${columns.labels[q]}`,
    xTitle: withUnit(columns.labels[q], unit(q, grid.q)),
    yTitle: withUnit(columns.labels[qdot], unit(qdot, grid.qdot)) });
  const wrap = angle ? ` · ${columns.labels[q]} wrapped onto [${fourDigits(angle.lower)}, ${fourDigits(angle.upper)})` : "";
  return `${pairs.length} trajectories${wrap}`;
}

// The charts of a job's bundles: [ArtifactChart], each loaded with its one artifact.
export function bundleCharts(jobId, artifacts) {
  const charts = [];
  const add = (group, title, artifact, draw, size = {}) => {
    const chart = new ArtifactChart(group, title, { ...size, draw,
      describe: (a) => `${a.name} (${a.shape.join(" × ")})` });
    charts.push(chart);
    chart.load(jobId, [artifact]);
  };
  for (const a of artifacts.filter(isBundle)) {
    if (a.shape.length === 2) {
      add(`bundle-${a.name}`, `${a.name} of every trajectory`, a, (c, t) => drawOverTime(c, t, null));
      continue;
    }
    const labels = axes(a)[2].labels;
    labels.forEach((label, q) => {
      const qdot = labels.indexOf(`${label}_dot`);
      if (qdot >= 0) {
        const grid = { q: gridAxisNamed(artifacts, label), qdot: gridAxisNamed(artifacts, labels[qdot]) };
        add(`bundle-${a.name}-${label}`, `phase portrait ${label}`, a,
          (c, t) => drawPortrait(c, t, q, qdot, grid), { width: 560, height: 400 });
      } else if (!label.endsWith("_dot") || labels.indexOf(label.slice(0, -4)) < 0) {
        add(`bundle-${a.name}-${label}`, `${label} of every trajectory`, a, (c, t) => drawOverTime(c, t, q));
      }
    });
  }
  return charts;
}
