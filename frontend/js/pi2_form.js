// The pi2 job form: PI²-WG learning of a RABBIT gait (Anjidani et al. 2017; the `pi2` kind of
// docs/architecture.md). Prefilled with small numbers for a quick try (20 updates, a short test
// walk); every field left out of the form takes the paper's default (core/pi2/learning.py).

import { SpecForm } from "./spec_form.js";
import { el } from "./dom.js";

// The API does not list the scenarios; core/pi2/scenarios.py (Table 2) does
// (tests/browser/test_dashboard_pi2.py holds the two together).
export const SCENARIOS = [
  { name: "flat", hint: "flat ground, v_des 0.8 m/s, Bezier degree 6" },
  { name: "force_-30_-100", hint: "a force (−30, −100) N on the torso top, v_des 0.8 m/s" },
  { name: "force_40_-100", hint: "a force (40, −100) N on the torso top, v_des 1.4 m/s" },
  { name: "slope_-18", hint: "downhill 18°, v_des 0.8 m/s" },
  { name: "slope_18", hint: "uphill 18°, v_des 0.5 m/s" },
];
const MODEL_ERRORS = ["", "ME1", "ME2", "ME3"]; // Table A.2; "": the controller's model is exact
// core/pi2/learning.py's UPDATE_RULES: Table 1's PI²-WG (the default, left out of the spec) or
// the simplified PI² of Remark 7.3
const UPDATE_RULES = [
  { name: "table1", label: "PI²-WG (Table 1)" },
  { name: "simplified", label: "simplified PI² (Remark 7.3)" },
];
// core/pi2/learning.py's LEARNED_GAITS: which Θ is tested, the last (the default, left out of
// the spec), the one of the cheapest noiseless rollout, or the cheapest that passes the test
const LEARNED_GAITS = [
  { name: "final", label: "the last Θ" },
  { name: "best", label: "the cheapest Θ" },
  { name: "passing", label: "the cheapest Θ that passes the test" },
];
// Table 3's gaits: "scenario/model error" → name
const GAITS = {
  "flat/": "G1", "flat/ME1": "G2", "force_-30_-100/": "G3", "force_-30_-100/ME2": "G4",
  "force_40_-100/": "G5", "force_40_-100/ME2": "G6", "slope_-18/": "G7", "slope_-18/ME3": "G8",
  "slope_18/": "G9", "slope_18/ME3": "G10",
};

export const QUICK_TRY = { updates: 20, rollouts: 10, steps: 300, seed: 0, test_steps: 3, continue_from: "" };

// [name, label, kind]: "number" inputs, "text" (left out when empty); in the order shown.
const FIELDS = [
  ["updates", "updates", "number"], ["rollouts", "rollouts per update", "number"],
  ["steps", "samples per rollout (of 10 ms)", "number"], ["seed", "seed", "number"],
  ["test_steps", "test walk: steps (0: none)", "number"],
  ["continue_from", "continue from job (id, optional)", "text"],
];

export class PI2Form extends SpecForm {
  constructor(form, onSubmitted) {
    super(form, "pi2", onSubmitted);
    const q = this.q;
    q("pi2-scenario").replaceChildren(...SCENARIOS.map((s) => el("option", { value: s.name }, s.name)));
    q("pi2-model_error").replaceChildren(...MODEL_ERRORS.map((m) => el("option", { value: m }, m || "none")));
    q("pi2-update_rule").replaceChildren(...UPDATE_RULES.map((r) => el("option", { value: r.name }, r.label)));
    q("pi2-learned_gait").replaceChildren(...LEARNED_GAITS.map((g) => el("option", { value: g.name }, g.label)));
    q("pi2-fields").replaceChildren(...FIELDS.map(([name, label, kind]) => el("label", { class: "param", "data-field": name },
      el("span", {}, label),
      el("input", { name: `pi2-${name}`, testid: `pi2-${name}`, value: String(QUICK_TRY[name]),
        ...(kind === "number" ? { type: "number", step: "1", required: "" } : { type: "text" }) }))));
    q("pi2-scenario").addEventListener("change", () => this.render());
    q("pi2-model_error").addEventListener("change", () => this.render());
    this.render();
  }

  // Prefill a continuation of a succeeded pi2 job: its full id (the list shows 8 characters),
  // its scenario and model error, which the user may change (a changed robot, Remark 7.4).
  continueFrom(job) {
    this.q("pi2-continue_from").value = job.id;
    this.q("pi2-scenario").value = job.spec.scenario || "flat";
    this.q("pi2-model_error").value = job.spec.model_error || "";
    this.render();
    this.q("pi2-continue_from").focus();
  }

  render() {
    const scenario = this.q("pi2-scenario").value;
    const error = this.q("pi2-model_error").value;
    const gait = GAITS[`${scenario}/${error}`];
    this.q("pi2-hint").textContent = SCENARIOS.find((s) => s.name === scenario).hint
      + (gait ? ` · Table 3's gait ${gait}` : "");
  }

  spec() {
    const out = { kind: "pi2", scenario: this.q("pi2-scenario").value };
    if (this.q("pi2-model_error").value) out.model_error = this.q("pi2-model_error").value;
    if (this.q("pi2-update_rule").value !== "table1") out.update_rule = this.q("pi2-update_rule").value;
    if (this.q("pi2-learned_gait").value !== "final") out.learned_gait = this.q("pi2-learned_gait").value;
    for (const [name, , kind] of FIELDS) {
      const value = this.q(`pi2-${name}`).value.trim();
      if (kind === "number") out[name] = Number(value);
      else if (value) out[name] = value;
    }
    return out;
  }
}
