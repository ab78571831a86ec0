// The job list (polled every second) and the detail panel of the selected job.

import { artifactUrl, cancelJob, deleteJob, downloadWithToken, getJob, getToken, listJobs, listWorkers } from "./api.js";
import { fourDigits } from "./heatmap.js";
import { LibraryView } from "./library_view.js";
import { RolloutView } from "./rollout_plot.js";
import { SliceView } from "./slice.js";
import { TrajectoryView } from "./trajectory_plot.js";

const TERMINAL = new Set(["succeeded", "failed", "cancelled"]);
const LIST_LIMIT = 100;     // GET /v1/jobs's default limit
const QUIET_S = 15;         // a running job's heartbeat beats every 0.5 s; this long silent is news
const shownFraction = new Map();   // job id → the bar's value, which never moves back

// Seconds as a person reads them: "42.0 s", "12 min 5 s", "1 h 41 min" (6073.0 s was shown).
export function duration(seconds) {
  const s = Number(seconds);
  if (!(s >= 60)) return `${s.toFixed(1)} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${Math.floor(s - 60 * m)} s`;
  return `${Math.floor(m / 60)} h ${m % 60} min`;
}

function cell(text, testid) {
  const td = document.createElement("td");
  td.textContent = text;
  if (testid) td.dataset.testid = testid;
  return td;
}

// Solves usually converge long before max_iterations, so the worker's ETA is the better guide.
// While a job runs its bar only moves forward: the ETA comes and goes, and a recipe's second
// solve starts its iterations again.
function fraction(job) {
  if (job.status === "succeeded") return 1;
  // a cancelled or failed job keeps the furthest its bar got (its last report may say less)
  const value = Math.max(shownFraction.get(job.id) || 0, estimate(job));
  shownFraction.set(job.id, value);
  return value;
}

function estimate(job) {
  const p = job.progress || {};
  if (p.elapsed_s > 0 && p.eta_s !== null && p.eta_s !== undefined) return p.elapsed_s / (p.elapsed_s + p.eta_s);
  if (p.stages > 0 && p.stage_index > 0) return (p.stage_index - 1) / p.stages; // a staged recipe
  const updates = job.spec && job.spec.params && job.spec.params.updates;
  if (p.runs > 0 && p.run > 0 && updates > 0) { // a recipe of several learnings (anjidani2017)
    return Math.min((p.run - 1 + (p.update || 0) / updates) / p.runs, 1);
  }
  const params = (job.spec && job.spec.params) || {};
  const max = job.spec && (job.spec.max_iterations || job.spec.updates || params.max_rounds); // dp, ddp / pi2, biped
  const done = p.iteration || p.update;
  return done && max ? Math.min(done / max, 1) : 0;
}

function progressText(job) {
  const p = job.progress || {};
  if (p.update !== undefined && p.update !== null) { // a pi2 job: learning updates
    const cost = p.cost !== undefined && p.cost !== null ? ` · cost ${Number(p.cost).toExponential(2)}` : "";
    const run = p.runs > 0 ? `${runText(p)} · ` : "";
    return `${run}update ${p.update}${cost}`;
  }
  if (p.stage) return job.status === "succeeded" ? `all ${p.stages} stages` : stageText(p);
  if (p.iteration === undefined || p.iteration === null) return "";
  let text = `${p.solve ? `${p.solve} · ` : ""}it ${p.iteration}`;
  if (p.residual !== undefined && p.residual !== null) text += ` · res ${Number(p.residual).toExponential(2)}`;
  if (job.status === "running" && p.eta_s !== undefined && p.eta_s !== null) text += ` · eta ${duration(p.eta_s)}`;
  return text;
}

// A recipe of several learnings (anjidani2017) reports which one runs.
function runText(p) {
  return `run ${p.run} of ${p.runs}${p.gait ? ` (${p.gait})` : ""}`;
}

// A recipe that runs as named stages (e.g. morimoto2003) reports the one under way.
function stageText(p) {
  return `stage ${p.stage_index} of ${p.stages}: ${p.stage}`;
}

function jobRow(job, onSelect) {
  const tr = document.createElement("tr");
  tr.dataset.testid = "job-row";
  tr.dataset.jobId = job.id;
  const status = cell("", "job-status");
  const bar = document.createElement("progress");
  bar.max = 1;
  bar.dataset.testid = "job-progress";
  const prog = cell("", null);
  prog.className = "progress";            // its text wraps: the list stays within its panel
  prog.append(bar, document.createTextNode(""));
  const id = cell(job.id.slice(0, 8), "job-id");
  id.title = job.id;
  tr.append(id, cell(job.kind), cell(""), status, prog, cell(""));
  tr.addEventListener("click", () => onSelect(job.id));
  tr.tabIndex = 0;                        // reachable by Tab, opened by Enter or Space
  tr.addEventListener("keydown", (e) => {
    if (e.key === "Enter" || e.key === " ") {
      e.preventDefault();
      onSelect(job.id);
    }
  });
  return tr;
}

// A row's cells from the job. Rows are kept and refilled on every poll, not rebuilt: a row
// replaced between a press and its release got no click (1–5 clicks of 20 were lost).
function fillRow(tr, job, selected) {
  tr.dataset.status = job.status;
  tr.classList.toggle("selected", selected);
  const spec = job.spec || {};
  const model = typeof spec.model === "string" ? spec.model
    : spec.model ? spec.model.name : spec.name || spec.scenario; // a recipe's name, a pi2 scenario
  const [, , modelCell, status, prog, created] = tr.cells;
  if (modelCell.textContent !== (model || "")) modelCell.replaceChildren(...breakable(model || ""));
  status.textContent = job.status;
  status.className = `status ${job.status}`;
  prog.firstChild.value = fraction(job);
  prog.lastChild.textContent = ` ${progressText(job)}`;
  created.textContent = job.created_at ? createdText(new Date(job.created_at), new Date()) : "";
  created.title = job.created_at || "";
}

// A recipe's name (martin2019_motion_library) may break after its underscores: unbroken, it
// pushed the "created" column out of the list's panel at 1280 px.
function breakable(name) {
  return name.split(/(?<=_)/).flatMap((part, i) => (i ? [document.createElement("wbr"), part] : [part]));
}

// The time of day for a job created today, else the date as well (a list spans days).
export function createdText(when, now) {
  const sameDay = when.toDateString() === now.toDateString();
  return sameDay ? when.toLocaleTimeString() : `${when.toLocaleDateString()} ${when.toLocaleTimeString()}`;
}

// What the worker registry says, so that a queued job's wait has a visible reason.
export function workerText(workers) {
  const ready = workers.filter((w) => w.state === "ready");
  const starting = workers.length - ready.length;
  const busy = ready.filter((w) => w.job_id).length;
  const startingText = starting ? `${starting} starting (loading its kernels)` : "";
  if (!ready.length) {
    return starting ? `No worker is ready yet: ${startingText}; queued jobs start once one is ready.`
      : "No worker is running: queued jobs wait until one starts (strider worker).";
  }
  const parts = [`${ready.length} ready (${busy} running a job, ${ready.length - busy} idle)`, startingText].filter(Boolean);
  return `Workers: ${parts.join(", ")}.`;
}

// The list shows one page of LIST_LIMIT jobs, newest first; "Older jobs" pages on through
// GET /v1/jobs?cursor=<the page's next>, and each page is polled like the first.
export class JobList {
  // pager: the note under the list and its "older" and "newer" buttons
  constructor(tbody, detail, filter, pager, workerNote) {
    this.tbody = tbody;
    this.detail = detail;
    this.filter = filter;
    this.pager = pager;
    this.workerNote = workerNote;
    this.selected = null;
    this.cursors = [];      // per page shown past the first: the next of the page before it
    this.next = null;       // the shown page's next
    filter.addEventListener("change", () => this.showPage([]));
    pager.older.addEventListener("click", () => {
      if (this.next) this.showPage([...this.cursors, this.next]).then(() => this.scrollToTop());
    });
    pager.newer.addEventListener("click", () => this.showPage(this.cursors.slice(0, -1)).then(() => this.scrollToTop()));
  }

  // The pager sits under a page of 100 rows: a shorter page left the window where the rows had
  // been, showing the forms, with the new page above it out of view.
  scrollToTop() {
    const table = this.tbody.closest("table");
    if (table.getBoundingClientRect().top < 0) table.scrollIntoView({ block: "start" });
  }

  showPage(cursors) {
    this.cursors = cursors;
    return this.refresh().catch(() => {});      // the next poll reports a lost connection
  }

  currentPage() {
    return `${this.filter.value}|${this.cursors[this.cursors.length - 1] || ""}`;
  }

  // A job just submitted from a form: the first page, where it is listed, and its detail.
  showSubmitted(id) {
    this.cursors = [];
    this.select(id);
  }

  // scroll: bring the detail into view (a click in the list; a submitted job stays put). The
  // address keeps the selection (#job=<id>), so a reload shows the same job.
  select(id, scroll = false) {
    this.selected = id;
    history.replaceState(null, "", `#job=${encodeURIComponent(id)}`);
    this.detail.show(id).then(() => { if (scroll) this.detail.root.scrollIntoView({ block: "start" }); },
      () => {});
    this.refresh();
  }

  forget(id) {
    if (this.selected === id) {
      this.selected = null;
      history.replaceState(null, "", location.pathname + location.search);
    }
    shownFraction.delete(id);
    return this.refresh();
  }

  async refresh() {
    const cursor = this.cursors[this.cursors.length - 1] || null;
    const page = this.currentPage();
    const [listed, registry] = await Promise.allSettled([listJobs(this.filter.value, cursor), listWorkers()]);
    this.showWorkers(registry);
    if (page !== this.currentPage()) return;   // a click moved to another page meanwhile
    if (listed.status === "rejected") {
      // a cursor the service no longer reads (it was upgraded): start again from the first page
      if (cursor && listed.reason.status === 422) return this.showPage([]);
      throw listed.reason;
    }
    const { jobs, next } = listed.value;
    this.next = next;
    this.showRows(jobs);
    this.showPager(jobs.length);
    const current = jobs.find((j) => j.id === this.selected);
    const shown = this.detail.job;
    if (current) this.detail.update(current);
    // a selected job the filter (or the list's limit) hides still needs its updates
    else if (shown && shown.id === this.selected && !TERMINAL.has(shown.status)) {
      this.detail.update(await getJob(this.selected));
    }
  }

  // The rows in the list's order, each kept from the last poll where it was there; the
  // table's children change only when the jobs listed or their order do.
  showRows(jobs) {
    const kept = new Map([...this.tbody.rows].map((tr) => [tr.dataset.jobId, tr]));
    const rows = jobs.map((job) => {
      const tr = kept.get(job.id) || jobRow(job, (id) => this.select(id, true));
      fillRow(tr, job, job.id === this.selected);
      return tr;
    });
    const same = rows.length === this.tbody.rows.length && rows.every((tr, i) => this.tbody.rows[i] === tr);
    if (!same) this.tbody.replaceChildren(...rows);
  }

  showPager(count) {
    const first = this.cursors.length * LIST_LIMIT;
    const { note, older, newer } = this.pager;
    const filtered = this.filter.value ? ` ${this.filter.value}` : "";
    note.textContent = !count ? (first ? "No older jobs." : `No${filtered} jobs.`)
      : first || count >= LIST_LIMIT ? `Jobs ${first + 1}–${first + count}, newest first.` : "";
    older.hidden = !this.next;
    newer.hidden = !first;
  }

  // registry: the settled GET /v1/workers (a 404: an older service, which has no registry)
  showWorkers(registry) {
    if (!this.workerNote) return;
    const workers = registry.status === "fulfilled" ? registry.value : null;
    const failed = !workers && registry.reason && registry.reason.status !== 404;
    this.workerNote.textContent = workers ? workerText(workers)
      : failed ? `Workers unknown: ${registry.reason.message}` : "";
    this.workerNote.classList.toggle("warning", failed || Boolean(workers && !workers.some((w) => w.state === "ready")));
  }

  // onError(message or null) tells the page whether the last poll reached the service.
  poll(intervalMs = 1000, onError = () => {}) {
    const tick = async () => {
      try {
        await this.refresh();
        onError(null);
      } catch (e) {
        onError(e.message);
      }
      setTimeout(tick, intervalMs);
    };
    tick();
  }
}

export class JobDetail {
  // onContinue(job): a succeeded pi2 job's "continue learning" button was pressed;
  // onDeleted(id): the shown job was deleted
  constructor(root, onContinue = () => {}, onDeleted = () => {}) {
    this.root = root;
    this.job = null;
    this.onDeleted = onDeleted;
    this.slice = new SliceView(root.querySelector("[data-testid=heatmap]"));
    this.rollout = new RolloutView(root.querySelector("[data-testid=rollout]"));
    this.trajectory = new TrajectoryView(root.querySelector("[data-testid=trajectory]"));
    this.library = new LibraryView(root.querySelector("[data-testid=library]"));
    root.querySelector("[data-testid=cancel-button]").addEventListener("click", () => this.cancel());
    root.querySelector("[data-testid=continue-button]").addEventListener("click", () => onContinue(this.job));
    root.querySelector("[data-testid=delete-button]").addEventListener("click", () => this.remove());
  }

  async show(id) {
    this.job = null;
    let job;
    try {
      job = await getJob(id);
    } catch (e) {
      if (e.status === 404) this.missing(id);
      throw e;
    }
    this.update(job);
  }

  // An address naming no job (mistyped, or deleted since): the panel says so, and nothing of
  // the job shown before stays.
  missing(id) {
    const q = (name) => this.root.querySelector(`[data-testid=${name}]`);
    this.root.hidden = false;
    q("detail-title").textContent = `No job ${id}`;
    q("job-error").textContent = "There is no such job: the address is mistyped, or the job was deleted.";
    q("job-error").hidden = false;
    for (const button of ["cancel-button", "continue-button", "delete-button"]) q(button).hidden = true;
    q("detail-progress-bar").value = 0;
    q("detail-progress").textContent = "";
    q("result-summary").replaceChildren();
    q("job-spec").textContent = "";
    q("artifact-list").replaceChildren();
    [this.slice, this.rollout, this.trajectory, this.library].forEach((view) => view.clear());
  }

  // The job's own error, else what the last action on it was answered (a refused delete):
  // that stays until the next action or another job, as the conflict may end meanwhile.
  showError(answer = "") {
    const error = this.root.querySelector("[data-testid=job-error]");
    error.textContent = answer || (this.job && this.job.error) || "";
    error.hidden = !error.textContent;
  }

  // A finished job and its artifacts, after the user confirms; a refusal (a job that reads
  // it is still waiting or running) is shown where errors are. The answer is for the job it
  // was asked of: another job shown meanwhile keeps its panel.
  async remove() {
    const job = this.job;
    if (!job || !window.confirm(`Delete job ${job.id} and its artifacts? This cannot be undone.`)) return;
    this.showError();
    const stillShown = () => this.job && this.job.id === job.id;
    try {
      await deleteJob(job.id);
    } catch (e) {
      if (stillShown()) this.showError(`Not deleted: ${e.message}`);
      return;
    }
    if (stillShown()) {
      this.job = null;
      this.root.hidden = true;
      [this.slice, this.rollout, this.trajectory, this.library].forEach((view) => view.clear());
    }
    this.onDeleted(job.id);
  }

  async cancel() {
    if (this.job) this.update({ ...this.job, ...(await cancelJob(this.job.id)) });
  }

  // Redraw only when something the panel shows changed, so polling keeps the slice view.
  async update(job) {
    const previous = this.job;
    if (previous && previous.id === job.id && previous.status === job.status && TERMINAL.has(job.status)) return;
    if (TERMINAL.has(job.status) && job.artifacts === undefined) job = await getJob(job.id);
    this.job = job;
    const q = (id) => this.root.querySelector(`[data-testid=${id}]`);
    this.root.hidden = false;
    q("detail-title").textContent = `Job ${job.id} · ${job.kind} · ${job.status}`;
    q("cancel-button").hidden = TERMINAL.has(job.status);
    q("cancel-button").disabled = Boolean(job.cancel_requested);
    q("cancel-button").textContent = job.cancel_requested ? "Cancel requested…" : "Cancel job";
    q("continue-button").hidden = !(job.kind === "pi2" && job.status === "succeeded");
    q("delete-button").hidden = !TERMINAL.has(job.status);
    q("detail-progress-bar").value = fraction(job);
    q("detail-progress").textContent = detailProgress(job);
    this.showError();
    q("result-summary").replaceChildren(...summaryRows(job.result));
    q("job-spec").textContent = JSON.stringify(job.spec, null, 2);
    const artifacts = job.artifacts || [];
    q("artifact-list").replaceChildren(...artifacts.map((a) => artifactItem(job.id, a)));
    if (job.status === "succeeded" && artifacts.length && (!previous || previous.id !== job.id || previous.status !== job.status)) {
      this.slice.load(job.id, artifacts);
      this.rollout.load(job.id, artifacts);
      this.trajectory.load(job, artifacts);
      this.library.load(job, artifacts);
    } else if (job.status !== "succeeded") {
      this.slice.clear();
      this.rollout.clear();
      this.trajectory.clear();
      this.library.clear();
    }
  }
}

// Scalars of the result at any depth (a recipe's gaits.G1.steps_walked), keys joined by dots;
// lists are left out (they are artifacts' business).
export function flatten(result, prefix = "") {
  return Object.entries(result).flatMap(([k, v]) => {
    const key = prefix ? `${prefix}.${k}` : k;
    if (Array.isArray(v) && v.every((x) => x === null || typeof x !== "object")) {
      return [[key, JSON.stringify(v)]];             // a list of numbers: one row
    }
    if (v && typeof v === "object") return flatten(Array.isArray(v) ? { ...v } : v, key);  // rows "rounds.0.cost"
    return [[key, v]];
  });
}

function detailProgress(job) {
  if (job.status === "succeeded") return job.status;  // its last progress report is stale
  const p = job.progress || {};
  const parts = [];
  if (p.stage) parts.push(stageText(p));
  if (p.runs > 0) parts.push(runText(p));
  if (p.solve) parts.push(`solve ${p.solve}`);
  if (p.iteration !== undefined && p.iteration !== null) parts.push(`iteration ${p.iteration}`);
  if (p.update !== undefined && p.update !== null) parts.push(`update ${p.update}`);
  if (p.cost !== undefined && p.cost !== null) parts.push(`cost ${Number(p.cost).toExponential(3)}`);
  if (p.rho !== undefined && p.rho !== null) parts.push(`ρ ${Number(p.rho).toExponential(2)}`);
  if (p.residual !== undefined && p.residual !== null) parts.push(`residual ${Number(p.residual).toExponential(2)}`);
  if (p.elapsed_s !== undefined && p.elapsed_s !== null) parts.push(`elapsed ${duration(p.elapsed_s)}`);
  if (job.status === "running" && p.eta_s !== undefined && p.eta_s !== null) parts.push(`ETA ${duration(p.eta_s)}`);
  if (TERMINAL.has(job.status)) return parts.length ? `${job.status} · last progress: ${parts.join(" · ")}` : job.status;
  const quiet = job.status === "running" && job.heartbeat_at ? (Date.now() - Date.parse(job.heartbeat_at)) / 1000 : 0;
  if (quiet > QUIET_S) {   // its worker was killed or cut off: the job is taken over after the stale limit
    parts.push(`no heartbeat for ${Math.round(quiet)} s: its worker may be lost`);
  }
  return parts.join(" · ") || job.status;
}

function summaryRows(result) {
  if (!result) return [];
  return flatten(result).map(([k, v]) => {
    const tr = document.createElement("tr");
    // four digits (fourDigits); the full value on hover
    const text = typeof v === "number" && !Number.isInteger(v) ? fourDigits(v)
      : v === null ? "—" : String(v);                  // null: the run gave no value
    // an id or a hash is cut (whole on hover); a sentence or a list of figures is read whole
    const token = /^[\w-]+$/.test(text);
    const shown = cell(token && text.length > 20 ? `${text.slice(0, 12)}…` : text);
    shown.title = v === null ? "no value" : String(v);
    tr.append(cell(k), shown);
    return tr;
  });
}

function artifactItem(jobId, artifact) {
  const li = document.createElement("li");
  const a = document.createElement("a");
  a.href = artifactUrl(jobId, artifact.name);
  a.download = `${jobId}-${artifact.name}.npy`;
  a.textContent = artifact.name;
  a.dataset.testid = "artifact-link";
  a.addEventListener("click", (e) => {
    if (!getToken()) return;
    e.preventDefault();
    downloadWithToken(a.href, a.download);
  });
  const shape = artifact.shape ? ` ${artifact.dtype || ""} [${artifact.shape.join("×")}]` : "";
  li.append(a, shape);
  return li;
}
