// The experiment submission form, rebuilt from GET /v1/experiments whenever the experiment
// changes. Only the parameters that differ from their defaults are sent; the service fills in
// the rest, so the stored spec shows what the user chose.

import { listExperiments, submitJob } from "./api.js";
import { el } from "./dom.js";

const $ = (sel, root = document) => root.querySelector(sel);
const PREFIX = "exp-";

// Flags (0 or 1) get a checkbox, numbers a number input, choices a select (a multiple one for
// a list of choices), text parameters (job ids) plain text, anything else (lists) JSON text.
function paramInput(p) {
  const attrs = { name: PREFIX + p.name, title: p.description || "" };
  if (p.flag) return el("input", { ...attrs, type: "checkbox", checked: p.default === 1 });
  if (p.choices && p.many) {
    const select = el("select", { ...attrs, multiple: "" }, ...p.choices.map((c) => el("option", { value: c }, c)));
    for (const option of select.options) option.selected = p.default.includes(option.value);
    return select;
  }
  if (p.choices) {
    const select = el("select", attrs, ...p.choices.map((c) => el("option", { value: c }, c)));
    select.value = String(p.default);
    return select;
  }
  if (typeof p.default === "number") {
    return el("input", { ...attrs, type: "number", step: "any", required: "", value: String(p.default) });
  }
  if (p.text) return el("input", { ...attrs, value: p.default });   // an id: plain text
  return el("input", { ...attrs, value: JSON.stringify(p.default) });
}

function parse(p, input) {
  if (p.flag) return input.checked ? 1 : 0;
  if (p.choices && p.many) return [...input.selectedOptions].map((o) => o.value);
  if (p.choices) return input.value;
  if (typeof p.default === "number") {
    const text = input.value.trim();
    const value = Number(text);
    if (text === "" || !Number.isFinite(value)) throw new Error(`parameter ${p.name}: not a number (${input.value})`);
    return value;
  }
  if (p.text) return input.value.trim();
  try { return JSON.parse(input.value); } catch { throw new Error(`parameter ${p.name}: not valid JSON (${input.value})`); }
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

export class ExperimentForm {
  constructor(form, onSubmitted) {
    this.form = form;
    this.onSubmitted = onSubmitted;
    this.experiments = [];
    this.inputs = new Map();     // recipe name → its parameter rows, kept with what was typed
    form.addEventListener("submit", (e) => { e.preventDefault(); this.submit(); });
    form.addEventListener("invalid", () => this.showError(""), true);   // as in SpecForm
    $("[name=experiment]", form).addEventListener("change", () => this.render());
  }

  async load() {
    this.experiments = await listExperiments();
    $("[name=experiment]", this.form).replaceChildren(
      ...this.experiments.map((x) => el("option", { value: x.name }, x.name)));
    this.render();
  }

  get experiment() {
    return this.experiments.find((x) => x.name === $("[name=experiment]", this.form).value);
  }

  render() {
    const experiment = this.experiment;
    if (!experiment) return;
    this.showError("");
    $("[data-testid=experiment-description]", this.form).textContent = experiment.description || "";
    // built once per recipe: switching to another and back keeps what was typed
    if (!this.inputs.has(experiment.name)) {
      this.inputs.set(experiment.name, experiment.params.map((p) =>
        el("label", { class: "param", "data-param": p.name },
          el("span", {}, p.unit ? `${p.name} [${p.unit}]` : p.name),
          paramInput(p),
          el("small", {}, p.description || ""))));
    }
    $("[data-testid=experiment-params]", this.form).replaceChildren(...this.inputs.get(experiment.name));
  }

  // The parameters whose inputs no longer hold the default.
  changed() {
    const out = {};
    for (const p of this.experiment.params) {
      const value = parse(p, this.form.elements[PREFIX + p.name]);
      if (!same(value, p.default)) out[p.name] = value;
    }
    return out;
  }

  spec() {
    if (!this.experiment) throw new Error("the experiments are still loading; try again in a moment");
    return { kind: "experiment", name: this.experiment.name, params: this.changed() };
  }

  showError(message) {
    const error = $("[data-testid=experiment-error]", this.form);
    error.textContent = message;
    error.hidden = !message;
  }

  async submit() {
    this.showError("");
    const button = $("[data-testid=experiment-submit]", this.form);
    button.disabled = true;
    try {
      const job = await submitJob(this.spec());
      this.onSubmitted(job);
    } catch (e) {
      this.showError(e.message);
    } finally {
      button.disabled = false;
    }
  }
}
