// Wires the dashboard together: token prompt, submission form, job list and detail.

import { getToken, onUnauthorized, setToken } from "./api.js";
import { DDPForm } from "./ddp_form.js";
import { el } from "./dom.js";
import { ExperimentForm } from "./experiment_form.js";
import { JobForm } from "./form.js";
import { JobDetail, JobList } from "./jobs.js";
import { PI2Form } from "./pi2_form.js";

const $ = (sel) => document.querySelector(sel);

// Every 401 waits on the same prompt; saving a token resolves them all.
let pending = null;
function promptForToken() {
  if (!pending) {
    const form = $("[data-testid=token-form]");
    $("[data-testid=token-message]").textContent = getToken()
      ? "The service rejected the token; enter another."
      : "This service needs an API token.";
    form.hidden = false;
    $("[data-testid=token-input]").focus();
    pending = new Promise((resolve) => {
      form.onsubmit = (e) => {
        e.preventDefault();
        setToken($("[data-testid=token-input]").value.trim());
        form.hidden = true;
        pending = null;
        renderTokenState();
        resolve(getToken());
      };
    });
  }
  return pending;
}

// A line under a form's button naming the job it just submitted: the list and the detail panel
// that show it are often out of view from the button, so the click seemed to do nothing.
function submittedNote(form, detailPanel) {
  const note = el("p", { class: "note", testid: "submitted-note", role: "status", hidden: true });
  form.append(note);
  form.addEventListener("submit", () => { note.hidden = true; });   // a new try: an error may follow
  return (job) => {
    const show = el("button", { type: "button", testid: "submitted-show" }, "Show it");
    show.addEventListener("click", () => detailPanel.scrollIntoView({ block: "start" }));
    note.replaceChildren(`Submitted job ${job.id.slice(0, 8)} (${job.status}). `, show);
    note.hidden = false;
  };
}

function renderTokenState() {
  $("[data-testid=token-state]").hidden = !getToken();
}

async function start() {
  onUnauthorized(promptForToken);
  renderTokenState();
  $("[data-testid=token-clear]").addEventListener("click", () => { setToken(""); renderTokenState(); });

  const kind = $("[data-testid=job-kind]");
  let pi2 = null;
  let list = null;
  const detail = new JobDetail($("[data-testid=job-detail]"), (job) => {
    kind.value = "pi2";
    kind.dispatchEvent(new Event("change"));
    pi2.continueFrom(job);
  }, (id) => list.forget(id));
  const pager = { note: $("[data-testid=job-list-note]"), older: $("[data-testid=older-jobs]"),
    newer: $("[data-testid=newer-jobs]") };
  list = new JobList($("[data-testid=job-list] tbody"), detail, $("[data-testid=status-filter]"),
    pager, $("[data-testid=worker-note]"));
  const submitted = (testid) => {
    const note = submittedNote($(`[data-testid=${testid}]`), detail.root);
    return (job) => {
      list.showSubmitted(job.id);
      note(job);
    };
  };
  const form = new JobForm($("[data-testid=submit-form]"), submitted("submit-form"));
  const experiments = new ExperimentForm($("[data-testid=experiment-form]"), submitted("experiment-form"));
  new DDPForm($("[data-testid=ddp-form]"), submitted("ddp-form"));
  pi2 = new PI2Form($("[data-testid=pi2-form]"), submitted("pi2-form"));
  kind.addEventListener("change", () => {
    $("[data-testid=submit-form]").hidden = kind.value !== "dp";
    $("[data-testid=ddp-form]").hidden = kind.value !== "ddp";
    $("[data-testid=pi2-form]").hidden = kind.value !== "pi2";
  });
  const chosenJob = () => {
    const chosen = /^#job=(.+)$/.exec(location.hash);
    if (!chosen) return null;
    try {
      return decodeURIComponent(chosen[1]);
    } catch {
      return chosen[1];   // a stray "%": it names no job, which the detail says (it threw)
    }
  };
  if (chosenJob()) list.select(chosenJob(), true);
  // an address edited by hand, or a link to another job, shows that job (a selection in the
  // page replaces the address without firing this)
  window.addEventListener("hashchange", () => {
    if (chosenJob() && chosenJob() !== list.selected) list.select(chosenJob(), true);
  });
  const connection = $("[data-testid=connection]");
  list.poll(1000, (message) => {
    connection.hidden = !message;
    connection.title = message || "";
  });
  const loadInto = async (loader, errorId, what) => {
    try {
      await loader.load();
    } catch (e) {
      $(`[data-testid=${errorId}]`).textContent = `Could not load ${what}: ${e.message}`;
      $(`[data-testid=${errorId}]`).hidden = false;
    }
  };
  await Promise.all([loadInto(form, "form-error", "models"), loadInto(experiments, "experiment-error", "experiments")]);
}

start();
