// The ddp job form: DDP or minimax DDP of a trajectory (docs/service.md, `ddp` kind).
// Each model comes with a task that runs as it is, refilled when the model is chosen: the
// swing leg's is Morimoto et al. 2003 Sec. V with the weights of the morimoto2003_swing_leg
// recipe, the five-link's a step of the morimoto2003 PD walker (tests/browser/test_dashboard_ddp.py
// holds both to their sources). Vectors and weights are JSON: a diagonal as a list of n
// numbers, or a full n×n matrix.

import { SpecForm } from "./spec_form.js";
import { el } from "./dom.js";

const rad = (deg) => (deg * Math.PI) / 180;

export const SWING_LEG_TASK = {
  model: "swing_leg", method: "minimax", params: {}, dt: 0.001, steps: 300,
  x0: [rad(15), 0, 0, 0], x_goal: [rad(-20), rad(20), 0, 0],
  P: [0.1, 0.1, 0.1, 0.1], R: [10, 10], P_N: [5000, 5000, 10, 10], G: [20, 20],
  max_iterations: 100, tolerance: 1e-7, second_order: true, raise_G: true,  // no saddle at the last steps
};

// The settled PD step of the morimoto2003 defaults (175 samples of 2 ms), from its first state
// to its last before the strike, with that recipe's P and R. Without the walking cycle's
// periodic penalty, minimax iterations with the paper's G (5, 20) diverge here; with 5000
// they converge.
export const FIVE_LINK_TASK = {
  model: "five_link", method: "minimax", params: {}, dt: 0.002, steps: 175,
  x0: [-0.0941, -0.1468, 0.2612, 0.1338, 0.0537, 3.4338, -4.449, 2.268, -0.3454, 0.6911],
  x_goal: [0.2054, -0.0547, -0.1313, -0.2616, 0.1457, 1.1393, 0.5393, -1.2141, 0.2134, 0.6191],
  P: Array(10).fill(0.25), R: Array(4).fill(3), P_N: [...Array(5).fill(1e4), ...Array(5).fill(10)],
  G: Array(5).fill(5000), max_iterations: 100, tolerance: 1e-7, second_order: true, raise_G: false,
};

// The API does not list DDP models (GET /v1/models holds the DP ones); core/ddp/spec.py does.
const MODELS = [
  { name: "swing_leg", task: SWING_LEG_TASK,
    hint: "state theta1, theta2 [rad], theta1_dot, theta2_dot [rad/s]; torques hip, knee [N·m]; disturbances hip, knee. "
    + "Prefilled: the task of Morimoto et al. 2003 Sec. V, (15°, 0°) → (−20°, 20°) in 0.3 s, about a straight "
    + "reference from zero torques; the morimoto2003_swing_leg experiment designs about its PD servo's "
    + "minimum-jerk walk and torques instead, so the two designs' costs differ." },
  { name: "five_link", task: FIVE_LINK_TASK,
    hint: "state q1…q5 [rad], q1_dot…q5_dot [rad/s]; 4 joint torques; 5 disturbances (ankle, joints). "
    + "The task below is one step of the PD walker, without the strike. "
    + "The paper's walking design (a periodic half cycle with its impact map) runs as the morimoto2003 experiment." },
];

// [name, label, kind]: "number" and "integer" inputs, "json" text, "check" boxes; in the order shown.
const FIELDS = [
  ["params", "model parameters", "json"],
  ["dt", "dt [s]", "number"], ["steps", "steps N", "integer"],
  ["x0", "x0", "json"], ["x_goal", "x_goal", "json"],
  ["P", "P (running, state)", "json"], ["R", "R (running, control)", "json"],
  ["P_N", "P_N (terminal)", "json"], ["G", "G (disturbance, minimax)", "json"],
  ["raise_G", "raise G where the game has no saddle (minimax)", "check"],
  ["max_iterations", "max iterations", "integer"], ["tolerance", "tolerance", "number"],
  ["second_order", "second-order dynamics terms (off: iLQR)", "check"],
];

function input(name, kind) {
  const attrs = { name: `ddp-${name}`, testid: `ddp-${name}` };
  if (kind === "check") return el("input", { ...attrs, type: "checkbox" });
  if (kind === "number" || kind === "integer") {
    return el("input", { ...attrs, type: "number", step: kind === "integer" ? "1" : "any", required: "" });
  }
  return el("input", { ...attrs, class: "json" });
}

function fill(field, kind, value) {
  if (kind === "check") field.checked = Boolean(value);
  else field.value = kind === "json" ? JSON.stringify(value) : String(value);
}

const nonFinite = (v) => (Array.isArray(v) ? v.some(nonFinite)
  : typeof v === "number" && !Number.isFinite(v));

export class DDPForm extends SpecForm {
  constructor(form, onSubmitted) {
    super(form, "ddp", onSubmitted);
    const q = this.q;
    q("ddp-model").replaceChildren(...MODELS.map((m) => el("option", { value: m.name }, m.name)));
    q("ddp-model").value = SWING_LEG_TASK.model;
    q("ddp-method").value = SWING_LEG_TASK.method;
    q("ddp-fields").replaceChildren(...FIELDS.map(([name, label, kind]) =>
      el("label", { class: kind === "check" ? "check" : "param", "data-field": name },
        el("span", {}, label), input(name, kind))));
    q("ddp-model").addEventListener("change", () => { this.fillTask(); this.render(); this.showError(""); });
    q("ddp-method").addEventListener("change", () => this.render());
    this.fillTask();
    this.render();
  }

  // The chosen model's task in every field (another model's vectors have the wrong sizes).
  fillTask() {
    const { task } = MODELS.find((m) => m.name === this.q("ddp-model").value);
    for (const [name, , kind] of FIELDS) fill(this.q(`ddp-${name}`), kind, task[name]);
  }

  render() {
    const model = MODELS.find((m) => m.name === this.q("ddp-model").value);
    this.q("ddp-model-hint").textContent = model.hint;
    const minimax = this.q("ddp-method").value === "minimax";
    this.q("ddp-G").disabled = !minimax;
    this.q("ddp-raise_G").disabled = !minimax;
  }

  spec() {
    const out = { kind: "ddp", model: this.q("ddp-model").value, method: this.q("ddp-method").value };
    for (const [name, , kind] of FIELDS) {
      const field = this.q(`ddp-${name}`);
      if (field.disabled) continue;
      if (kind === "check") out[name] = field.checked;
      else if (kind === "number" || kind === "integer") out[name] = Number(field.value);
      else {
        try { out[name] = JSON.parse(field.value); } catch { throw new Error(`${name}: not valid JSON (${field.value})`); }
      }
      // JSON.stringify would send Infinity (1e999) as null, and the server name a type error
      if (nonFinite(out[name])) throw new Error(`${name}: must hold finite numbers (${field.value} overflows)`);
    }
    return out;
  }
}
