// The DP submission form, rebuilt from GET /v1/models whenever the model changes.

import { listModels, submitJob } from "./api.js";
import { el } from "./dom.js";

const $ = (sel, root = document) => root.querySelector(sel);

const num = (name, value, attrs = {}) =>
  el("input", { type: "number", step: "any", name, value: String(value), required: true, ...attrs });

const isMatrix = (v) => Array.isArray(v) && v.length > 0 && Array.isArray(v[0]) && v[0].length > 0;

// Linear models take their dimensions from A (n×n) and B (n×m).
function dimensions(model, params) {
  let n = model.state_dim, m = model.action_dim;
  try {
    const A = params.A && JSON.parse(params.A), B = params.B && JSON.parse(params.B);
    if (isMatrix(A)) n = A.length;
    if (isMatrix(B)) m = B[0].length;
  } catch { /* keep the model's defaults until the JSON parses */ }
  return [n, m];
}

// JSON.parse reads 1e400 as Infinity, which JSON.stringify would send as null.
const allFinite = (v) => (Array.isArray(v) ? v.every(allFinite) : typeof v !== "number" || Number.isFinite(v));

// A hidden section's inputs are left out of the submission and of the browser's checks: an
// invalid one would block the form with no message where the user can see it.
function showSection(section, visible) {
  section.hidden = !visible;
  section.querySelectorAll("input, select, textarea").forEach((i) => { i.disabled = !visible; });
}

// Input names are `${prefix}-${field}-${i}`; rows without model names read x0, x1 / u0, u1.
function axisRows(prefix, count, names, units, defaults) {
  const rows = [];
  for (let i = 0; i < count; i++) {
    const label = (names && names[i]) || `${prefix === "action" ? "u" : "x"}${i}`;
    const unit = units && units[i] ? ` [${units[i]}]` : "";
    const d = defaults(i);
    const cells = [
      el("th", {}, label + unit),
      el("td", {}, num(`${prefix}-lower-${i}`, d.lower)),
      el("td", {}, num(`${prefix}-upper-${i}`, d.upper)),
    ];
    if ("divisions" in d) cells.push(el("td", {}, num(`${prefix}-divisions-${i}`, d.divisions, { min: 2, step: 1 })));
    if ("periodic" in d) {
      cells.push(el("td", {}, el("input", { type: "checkbox", name: `${prefix}-periodic-${i}`, checked: d.periodic })));
    }
    rows.push(el("tr", {}, ...cells));
  }
  return rows;
}

function table(headers, rows, testid) {
  return el("table", { class: "axes", testid }, el("tr", {}, ...headers.map((h) => el("th", {}, h))), ...rows);
}

// The input a pydantic error's loc (["body", "dp", "grid", "upper", 1]) names on this form.
function inputName(loc) {
  const path = loc.filter((p) => p !== "body" && p !== "dp" && p !== "min_time" && p !== "discounted");
  const [head, field, i] = path;
  const axes = { grid: "grid", actions: "action" };
  if (head in axes && typeof i === "number") return `${axes[head]}-${field}-${i}`;
  if (head === "cost" && field === "target" && typeof path[3] === "number") return `target-${path[2]}-${path[3]}`;
  if (head === "cost" && field === "gamma") return "gamma";
  if (head === "actions" && (field === "samples" || field === "seed")) return `action-${field}`;
  if (head === "model" && field === "params" && i !== undefined) return `param-${i}`;
  if (head === "max_iterations") return "max-iterations";
  return ["dt", "tolerance"].includes(head) ? head : null;
}

export class JobForm {
  constructor(form, onSubmitted) {
    this.form = form;
    this.onSubmitted = onSubmitted;
    this.models = [];
    form.addEventListener("submit", (e) => { e.preventDefault(); this.submit(); });
    form.addEventListener("invalid", () => { $("[data-testid=form-error]", form).hidden = true; }, true);
    $("[name=model]", form).addEventListener("change", () => this.renderModel());
    $("[name=cost-type]", form).addEventListener("change", () => this.renderCost());
    $("[name=action-mode]", form).addEventListener("change", () => this.renderActionMode());
  }

  async load() {
    this.models = await listModels();
    const select = $("[name=model]", this.form);
    select.replaceChildren(...this.models.map((m) => el("option", { value: m.name }, m.name)));
    this.renderModel();
  }

  get model() {
    return this.models.find((m) => m.name === $("[name=model]", this.form).value);
  }

  renderModel() {
    const model = this.model;
    if (!model) return;
    const error = $("[data-testid=form-error]", this.form);   // one about the models not loaded
    error.textContent = "";
    error.hidden = true;
    $("[data-testid=model-description]", this.form).textContent = model.description || "";
    const rows = model.params.map((p) => el("label", { class: "param" },
      el("span", {}, p.unit ? `${p.name} [${p.unit}]` : p.name),
      el("input", { name: `param-${p.name}`, value: JSON.stringify(p.default), title: p.description || "" }),
      el("small", {}, p.description || "")));
    const box = $("[data-testid=model-params]", this.form);
    box.replaceChildren(...rows);
    // the tables are rebuilt only when a linear model's A or B changes their sizes: a rebuild
    // would throw away every bound the user typed
    box.querySelectorAll("input").forEach((i) => i.addEventListener("change", () => {
      const [n, m] = dimensions(this.model, this.paramText());
      if (n !== this.stateDim || m !== this.actionDim) this.renderAxes();
    }));
    this.renderAxes();
  }

  paramText() {
    const out = {};
    this.form.querySelectorAll("[name^=param-]").forEach((i) => { out[i.name.slice(6)] = i.value; });
    return out;
  }

  renderAxes() {
    const model = this.model;
    const [n, m] = dimensions(model, this.paramText());
    const periodic = (i) => Boolean(model.periodic && model.periodic[i]);
    const names = n === model.state_dim ? model.state_names : null;
    const units = n === model.state_dim ? model.state_units : null;
    // The model's suggested box when the dimensions are the described ones, else ±3 (±π if periodic).
    const given = (b, k, i) => (b && b.lower.length === k ? { lower: b.lower[i], upper: b.upper[i] } : null);
    const round = (b) => ({ lower: Number(b.lower.toFixed(6)), upper: Number(b.upper.toFixed(6)) });
    // a periodic axis keeps ±π whole: its period is upper − lower, which must be 2π
    const span = (i) => (periodic(i) ? { lower: -Math.PI, upper: Math.PI }
      : round(given(model.state_bounds, n, i) || { lower: -3, upper: 3 }));
    $("[data-testid=grid-axes]", this.form).replaceChildren(table(
      ["state", "lower", "upper", "divisions", "periodic"],
      axisRows("grid", n, names, units, (i) => ({ ...span(i), divisions: 41, periodic: periodic(i) })), "grid-table"));
    $("[data-testid=action-axes]", this.form).replaceChildren(table(
      ["action", "lower", "upper", "divisions"],
      axisRows("action", m, m === model.action_dim ? model.action_names : null,
        m === model.action_dim ? model.action_units : null,
        (i) => ({ ...round(given(model.action_bounds, m, i) || { lower: -1, upper: 1 }), divisions: 3 })),
      "action-table"));
    $("[data-testid=target-axes]", this.form).replaceChildren(table(
      ["target", "lower", "upper"],
      axisRows("target", n, names, units, () => ({ lower: -0.2, upper: 0.2 })), "target-table"));
    this.stateDim = n;
    this.actionDim = m;
    this.renderCost();
    this.renderActionMode();
  }

  renderCost() {
    const type = $("[name=cost-type]", this.form).value;
    showSection($("[data-testid=cost-min-time]", this.form), type === "min_time");
    showSection($("[data-testid=cost-discounted]", this.form), type === "discounted");
  }

  renderActionMode() {
    const sampled = $("[name=action-mode]", this.form).value === "sampled";
    showSection($("[data-testid=action-sampling]", this.form), sampled);
    this.form.querySelectorAll("[name^=action-divisions-]").forEach((i) => { i.disabled = sampled; });
  }

  // The fields the service's 422 names are marked (a red outline), the form's first focused.
  markFields(errors) {
    const inputs = errors.map((e) => inputName(e.loc || [])).map((n) => n && this.form.elements[n])
      .filter((i) => i && !i.disabled)
      .sort((a, b) => (a.compareDocumentPosition(b) & Node.DOCUMENT_POSITION_FOLLOWING ? -1 : 1));
    inputs.forEach((i) => i.setAttribute("aria-invalid", "true"));
    if (inputs.length) inputs[0].focus();      // the first in the form's order
  }

  values(prefix, field, count, parse = Number) {
    return Array.from({ length: count }, (_, i) => {
      const input = this.form.elements[`${prefix}-${field}-${i}`];
      return input.type === "checkbox" ? input.checked : parse(input.value);
    });
  }

  spec() {
    const f = this.form.elements;
    if (!this.model) throw new Error("the models are still loading; try again in a moment");
    const params = {};
    for (const [name, text] of Object.entries(this.paramText())) {
      try { params[name] = JSON.parse(text); } catch { throw new Error(`parameter ${name}: not valid JSON (${text})`); }
      if (!allFinite(params[name])) throw new Error(`parameter ${name}: ${text} is not a finite number`);
      if ((name === "A" || name === "B") && this.model.name === "linear" && !isMatrix(params[name])) {
        throw new Error(`parameter ${name}: a matrix is a list of rows, e.g. ${name === "A" ? "[[0, 1], [0, 0]]" : "[[0], [1]]"}`);
      }
    }
    const n = this.stateDim, m = this.actionDim;
    const actions = { lower: this.values("action", "lower", m), upper: this.values("action", "upper", m) };
    if (f["action-mode"].value === "sampled") {
      actions.samples = Number(f["action-samples"].value);
      actions.seed = Number(f["action-seed"].value);
    } else {
      actions.divisions = this.values("action", "divisions", m);
    }
    const cost = f["cost-type"].value === "min_time"
      ? { type: "min_time", target: { lower: this.values("target", "lower", n), upper: this.values("target", "upper", n) } }
      : { type: "discounted", gamma: Number(f.gamma.value) };
    return {
      kind: "dp",
      model: { name: this.model.name, params },
      grid: {
        lower: this.values("grid", "lower", n), upper: this.values("grid", "upper", n),
        divisions: this.values("grid", "divisions", n), periodic: this.values("grid", "periodic", n),
      },
      actions, cost,
      dt: Number(f.dt.value), tolerance: Number(f.tolerance.value),
      max_iterations: Number(f["max-iterations"].value),
    };
  }

  async submit() {
    const error = $("[data-testid=form-error]", this.form);
    error.textContent = "";
    error.hidden = true;
    const button = $("[data-testid=submit-button]", this.form);
    button.disabled = true;
    this.form.querySelectorAll("[aria-invalid]").forEach((i) => i.removeAttribute("aria-invalid"));
    try {
      const job = await submitJob(this.spec());
      this.onSubmitted(job);
    } catch (e) {
      error.textContent = e.message;
      error.hidden = false;
      this.markFields(e.detail || []);
    } finally {
      button.disabled = false;
    }
  }
}
