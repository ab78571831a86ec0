// The ddp job form: DDP or minimax DDP of a trajectory (docs/service.md, `ddp` kind).
// Prefilled with the swing-leg task of Morimoto et al. 2003 Sec. V, with the weights of the
// morimoto2003_swing_leg recipe (tests/browser/test_dashboard_ddp.py holds the two together).
// Vectors and weights are JSON: a diagonal as a list of n numbers, or a full n×n matrix.

import { SpecForm } from "./spec_form.js";
import { el } from "./dom.js";

const rad = (deg) => (deg * Math.PI) / 180;

// The API does not list DDP models (GET /v1/models holds the DP ones); core/ddp/spec.py does.
const MODELS = [
  { name: "swing_leg", hint: "state theta1, theta2 [rad], theta1_dot, theta2_dot [rad/s]; torques hip, knee [N·m]; disturbances hip, knee" },
  { name: "five_link", hint: "state q1…q5 [rad], q1_dot…q5_dot [rad/s]; 4 joint torques; 5 disturbances (ankle, joints). "
    + "The fields below still hold the swing leg's task: give x0, x_goal and P with 10 numbers, R with 4, G with 5. "
    + "The paper's walking design (a periodic half cycle with its impact map) runs as the morimoto2003 experiment." },
];

export const SWING_LEG_TASK = {
  model: "swing_leg", method: "minimax", params: {}, dt: 0.001, steps: 300,
  x0: [rad(15), 0, 0, 0], x_goal: [rad(-20), rad(20), 0, 0],
  P: [0.1, 0.1, 0.1, 0.1], R: [10, 10], P_N: [5000, 5000, 10, 10], G: [20, 20],
  max_iterations: 100, tolerance: 1e-7, second_order: true, raise_G: false,
};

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

function input(name, kind, value) {
  const attrs = { name: `ddp-${name}`, testid: `ddp-${name}` };
  if (kind === "check") return el("input", { ...attrs, type: "checkbox", checked: Boolean(value) });
  if (kind === "number" || kind === "integer") {
    return el("input", { ...attrs, type: "number", step: kind === "integer" ? "1" : "any", required: "",
      value: String(value) });
  }
  return el("input", { ...attrs, class: "json", value: JSON.stringify(value) });
}

const nonFinite = (v) => (Array.isArray(v) ? v.some(nonFinite)
  : typeof v === "number" && !Number.isFinite(v));

export class DDPForm extends SpecForm {
  constructor(form, onSubmitted) {
    super(form, "ddp", onSubmitted);
    const task = SWING_LEG_TASK;
    const q = this.q;
    q("ddp-model").replaceChildren(...MODELS.map((m) => el("option", { value: m.name }, m.name)));
    q("ddp-model").value = task.model;
    q("ddp-method").value = task.method;
    q("ddp-fields").replaceChildren(...FIELDS.map(([name, label, kind]) =>
      el("label", { class: kind === "check" ? "check" : "param", "data-field": name },
        el("span", {}, label), input(name, kind, task[name]))));
    q("ddp-model").addEventListener("change", () => this.render());
    q("ddp-method").addEventListener("change", () => this.render());
    this.render();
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
