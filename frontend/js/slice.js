// Heatmap controls for a finished job: which artifact, which two axes, where the others sit.

import { getSlice } from "./api.js";
import { axisPoints, axisTitle, drawHeatmap, formatTick, isGridAxis } from "./heatmap.js";

const PREFERRED = ["value", "time", "policy", "basin"];

function option(value, text) {
  const o = document.createElement("option");
  o.value = value;
  o.textContent = text;
  return o;
}

// A policy's axes end with a component axis ({name, labels, units}) that has no bounds.
const gridAxes = (artifact) => (artifact.axes || []).filter(isGridAxis);

export class SliceView {
  constructor(root) {
    this.root = root;
    this.q = (id) => root.querySelector(`[data-testid=${id}]`);
    this.canvas = this.q("heatmap-canvas");
    this.requests = 0;            // slices asked for: only the latest one is drawn
    for (const id of ["heatmap-artifact", "heatmap-axis-x", "heatmap-axis-y"]) {
      this.q(id).addEventListener("change", () => (id === "heatmap-artifact" ? this.renderAxes() : this.renderAt()));
    }
    this.q("heatmap-component").addEventListener("change", () => this.draw());
  }

  clear() {
    this.root.hidden = true;
    this.jobId = null;
  }

  load(jobId, artifacts) {
    this.jobId = jobId;
    this.artifacts = artifacts.filter((a) => gridAxes(a).length >= 2);
    if (!this.artifacts.length) return this.clear();
    this.artifacts.sort((a, b) => rank(a.name) - rank(b.name));
    this.root.hidden = false;
    this.q("heatmap-artifact").replaceChildren(...this.artifacts.map((a) => option(a.name, a.name)));
    this.renderAxes();
  }

  get artifact() {
    return this.artifacts.find((a) => a.name === this.q("heatmap-artifact").value);
  }

  renderAxes() {
    const axes = gridAxes(this.artifact);
    const options = () => axes.map((a, i) => option(i, axisTitle(a) || `axis ${i}`));
    this.q("heatmap-axis-x").replaceChildren(...options());
    this.q("heatmap-axis-y").replaceChildren(...options());
    this.q("heatmap-axis-x").value = "0";
    this.q("heatmap-axis-y").value = "1";
    const shape = this.artifact.shape || [];
    const components = shape.length > axes.length ? shape[shape.length - 1] : 1;
    const extra = (this.artifact.axes || []).find((a) => !isGridAxis(a)) || {};
    const names = Array.from({ length: components }, (_, k) => axisTitle({
      name: (extra.labels && extra.labels[k]) || `component ${k}`,
      unit: (extra.units && extra.units[k]) || extra.unit }));   // one unit each, or one for all
    const used = names.map((_, k) => k).filter((k) => !(extra.unused || []).includes(k));
    this.q("heatmap-component").replaceChildren(...used.map((k) => option(k, names[k])));
    this.q("heatmap-component-label").hidden = used.length < 2;
    this.q("heatmap-component-name").textContent = extra.name || "component";  // action, quantity …
    this.componentNames = components > 1 || extra.labels ? names : null;
    this.componentUnit = extra.unit || "";       // a single action's unit (the pendulum's N*m)
    this.renderAt();
  }

  // One slider per axis not shown, over that axis's grid points, starting in the middle.
  // "time [s]", "policy: hip_torque [N*m]": what the colours mean.
  title(component) {
    const artifact = this.artifact;
    if (this.componentNames) return `${artifact.name}: ${this.componentNames[component]}`;
    const attrs = artifact.attrs || {};
    const unit = attrs.unit || this.componentUnit;
    const name = attrs.quantity && attrs.quantity !== artifact.name && this.componentUnit
      ? `${artifact.name}: ${attrs.quantity}` : artifact.name;     // "policy: hip_torque [N*m]"
    return unit ? `${name} [${unit}]` : name;
  }

  renderAt() {
    const shown = this.shownAxes();
    const sliders = gridAxes(this.artifact).map((axis, i) => {
      if (shown.includes(i)) return null;
      const coords = axisPoints(axis);
      const label = document.createElement("label");
      const input = document.createElement("input");
      Object.assign(input, { type: "range", min: 0, max: coords.length - 1, step: 1, value: Math.floor(coords.length / 2) });
      input.dataset.axis = i;
      const text = document.createElement("span");
      const show = () => { text.textContent = `${axisTitle(axis)} = ${formatTick(coords[input.value])}`; };
      input.addEventListener("input", show);
      input.addEventListener("change", () => this.draw());
      show();
      label.append(input, text);
      return label;
    }).filter(Boolean);
    this.q("heatmap-at").replaceChildren(...sliders);
    this.draw();
  }

  shownAxes() {
    return [Number(this.q("heatmap-axis-x").value), Number(this.q("heatmap-axis-y").value)];
  }

  async draw() {
    const ticket = ++this.requests;
    const [x, y] = this.shownAxes();
    const message = this.q("heatmap-message");
    if (x === y) {
      message.textContent = "Choose two different axes.";
      this.blank();
      return;
    }
    const artifact = this.artifact;
    const axes = gridAxes(artifact);
    const at = [...this.q("heatmap-at").querySelectorAll("input")].map((input) =>
      axisPoints(axes[Number(input.dataset.axis)])[input.value]);
    message.textContent = "loading…";
    try {
      const component = Number(this.q("heatmap-component").value || 0);
      const slice = await getSlice(this.jobId, artifact.name, [x, y], at, component);
      if (ticket !== this.requests) return;      // a newer choice was made meanwhile
      drawHeatmap(this.canvas, slice, axes[x], axes[y], this.title(component));
      this.canvas.dataset.artifact = artifact.name;
      const finite = slice.values.some((row) => row.some((v) => v !== null && Number.isFinite(v)));
      message.textContent = finite ? "" : "This slice holds no finite values.";
    } catch (e) {
      if (ticket === this.requests) message.textContent = e.message;
    }
  }

  blank() {
    const context = this.canvas.getContext("2d");
    context.clearRect(0, 0, this.canvas.width, this.canvas.height);
    delete this.canvas.dataset.artifact;
  }
}

// The value table first, then time, policy and basin ("running_value_double" ranks as value).
function rank(name) {
  const k = PREFERRED.findIndex((p) => name === p || name.split("_").includes(p));
  return k < 0 ? PREFERRED.length : k;
}
