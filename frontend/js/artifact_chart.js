// One chart of the detail panel: a selector over some artifacts of the job, a canvas, and a
// message line. Choosing an artifact reads it (`read(jobId, name)`: as JSON, unless told
// otherwise) and hands it to `draw(canvas, table)`.

import { getArtifactJson } from "./api.js";
import { el } from "./dom.js";

export class ArtifactChart {
  // group names the chart (data-group); describe(artifact) is the option's text.
  constructor(group, title, { width = 900, height = 280, describe = (a) => a.name,
    read = getArtifactJson, draw }) {
    this.select = el("select", { testid: "chart-artifact" });
    this.message = el("span", { testid: "chart-message", class: "hint" });
    this.canvas = el("canvas", { testid: "chart-canvas", width, height });
    this.root = el("div", { testid: "artifact-chart", class: "chart", "data-group": group },
      el("div", { class: "controls" }, el("strong", {}, title),
        el("label", {}, "artifact ", this.select), this.message),
      this.canvas);
    this.describe = describe;
    this.read = read;
    this.drawTable = draw;
    this.generation = 0;
    this.select.addEventListener("change", () => this.draw());
  }

  load(jobId, artifacts) {
    this.jobId = jobId;
    this.select.replaceChildren(...artifacts.map((a) => el("option", { value: a.name }, this.describe(a))));
    return this.draw();
  }

  // Later choices win: a slow response for an earlier artifact is dropped.
  async draw() {
    const name = this.select.value;
    const generation = ++this.generation;
    this.message.textContent = "loading…";
    let table;
    try {
      table = await this.read(this.jobId, name);
    } catch (e) {
      if (generation === this.generation) this.message.textContent = e.message;
      return;
    }
    if (generation !== this.generation) return;
    this.message.textContent = this.drawTable(this.canvas, table) || "";
    this.canvas.dataset.artifact = name;
  }

  discard() {
    this.generation++;
    this.root.remove();
  }
}
