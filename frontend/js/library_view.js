// A motion library job's trajectories (martin2019_motion_library): the user gives a start
// (apex height, forward and vertical speed, and optionally the phase), the service's k-d tree
// finds the stored trajectory that starts nearest, and its z, x_dot, z_dot are drawn against
// time, shaded by contact phase as a rollout is.

import { libraryNearest } from "./api.js";
import { formatTick } from "./heatmap.js";
import { CHARTS, phaseBands, withUnit } from "./rollout_plot.js";
import { COLOURS, drawLines } from "./line_plot.js";

const PARTS = ["library_starts", "library_offsets", "library_rows"];
const PHASE_NAMES = ["flight apex", "single-support apex"];

export const isLibrary = (artifacts) => PARTS.every((p) => artifacts.some((a) => a.name === p));

const middle = (params, name) => (params[`${name}_low`] + params[`${name}_high`]) / 2;

export class LibraryView {
  constructor(root) {
    this.root = root;
    this.q = (id) => root.querySelector(`[data-testid=${id}]`);
    this.generation = 0;
    this.q("library-form").addEventListener("submit", (e) => { e.preventDefault(); this.find(); });
  }

  clear() {
    this.root.hidden = true;
    this.jobId = null;
    this.generation++;
  }

  // Starts at the middle of the library's flight-apex grid, so a trajectory shows at once.
  load(job, artifacts) {
    if (!isLibrary(artifacts)) return this.clear();
    this.jobId = job.id;
    this.root.hidden = false;
    const params = (job.spec && job.spec.params) || {};
    const shown = (v) => String(Number(v.toPrecision(12)));     // 1.05, not 1.0499999999999998
    this.q("library-z").value = shown(middle(params, "apex_z"));
    this.q("library-x-dot").value = shown(middle(params, "x_dot"));
    this.q("library-z-dot").value = "0";
    this.q("library-phase").value = "flight";
    return this.find();
  }

  async find() {
    const state = ["library-z", "library-x-dot", "library-z-dot"].map((id) => Number(this.q(id).value));
    const message = this.q("library-message");
    const generation = ++this.generation;
    if (!state.every(Number.isFinite) || ["library-z", "library-x-dot", "library-z-dot"].some((id) => this.q(id).value === "")) {
      message.textContent = "give z, x_dot and z_dot as numbers";
      this.blank();                                  // the last trajectory is not this query's
      return;
    }
    message.textContent = "looking up…";
    let hit;
    try {
      hit = await libraryNearest(this.jobId, state, this.q("library-phase").value);
    } catch (e) {
      if (generation !== this.generation) return;
      message.textContent = e.message;
      this.blank();                                  // the last trajectory is not this answer
      return;
    }
    if (generation !== this.generation) return;     // a newer lookup, or another job
    this.draw(hit);
    const s = hit.start;
    message.textContent = `trajectory ${hit.index}: ${PHASE_NAMES[s.phase] || `phase ${s.phase}`} at z ${formatTick(s.z)} m, `
      + `x_dot ${formatTick(s.x_dot)}, z_dot ${formatTick(s.z_dot)} m/s · distance ${formatTick(hit.distance)} (in steps of 0.01 m, 0.1 m/s) · `
      + `${hit.rows.length} rows · lookup ${formatTick(hit.lookup_us)} µs`;
  }

  blank() {
    const canvas = this.q("library-canvas");
    canvas.getContext("2d").clearRect(0, 0, canvas.width, canvas.height);
    delete canvas.dataset.index;
  }

  draw(hit) {
    const column = (label) => {
      const k = hit.columns.indexOf(label);
      return hit.rows.map((row) => (row[k] === null ? NaN : row[k]));
    };
    const time = column("time");
    const chart = CHARTS[0];                        // the body state, as a rollout's
    const series = chart.columns.map((c, i) => ({ name: c, label: withUnit(c), values: column(c),
      colour: COLOURS[i % COLOURS.length] }));
    const canvas = this.q("library-canvas");
    drawLines(canvas, time, series, { title: `trajectory ${hit.index}`, yTitle: chart.yTitle,
      xTitle: withUnit("time"), bands: phaseBands(time, column("phase")) });
    canvas.dataset.index = String(hit.index);
  }
}
