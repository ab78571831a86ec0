// Calls to the Strider v1 API. Adds the bearer token from localStorage; a 401 asks
// for a token (via the handler main.js installs) and retries once it is given.

const TOKEN_KEY = "strider.token";
let askForToken = async () => null;

export class ApiError extends Error {
  // detail: the body's pydantic error list, when it has one (each with its field's `loc`)
  constructor(status, message, detail = null) {
    super(message);
    this.status = status;
    this.detail = detail;
  }
}

export function getToken() {
  return localStorage.getItem(TOKEN_KEY) || "";
}

export function setToken(token) {
  if (token) localStorage.setItem(TOKEN_KEY, token);
  else localStorage.removeItem(TOKEN_KEY);
}

export function onUnauthorized(handler) {
  askForToken = handler;
}

function headers(extra = {}) {
  const token = getToken();
  return token ? { ...extra, Authorization: `Bearer ${token}` } : extra;
}

// FastAPI puts the reason in `detail`: a string, or a list of pydantic errors.
export function detailText(body, status) {
  const detail = body && typeof body === "object" && "detail" in body ? body.detail : body;
  if (Array.isArray(detail)) {
    return detail.map((e) => {
      const loc = (e.loc || []).filter((p) => p !== "body").join(".");
      return loc ? `${loc}: ${e.msg}` : e.msg || JSON.stringify(e);
    }).join("; ");
  }
  if (detail === undefined || detail === null || detail === "") return `HTTP ${status}`;
  return typeof detail === "string" ? detail : JSON.stringify(detail);
}

export async function request(method, path, body) {
  const sent = getToken();
  const init = { method, headers: headers(body ? { "Content-Type": "application/json" } : {}) };
  if (body !== undefined) init.body = JSON.stringify(body);
  const response = await fetch(path, init);
  if (response.status === 401) {
    // A request sent before the user saved a token comes back 401 after the prompt closed;
    // it retries with the new token instead of asking again.
    const now = getToken();
    const token = now && now !== sent ? now : await askForToken();
    if (token) return request(method, path, body);
  }
  if (!response.ok) {
    // the body is read once, as text: a failed response.json() would have used it up
    const text = await response.text().catch(() => "");
    let parsed;
    try { parsed = JSON.parse(text); } catch { parsed = text.slice(0, 300); }
    const list = parsed && Array.isArray(parsed.detail) ? parsed.detail : null;
    throw new ApiError(response.status, detailText(parsed, response.status), list);
  }
  return response;
}

export const getJson = async (path) => (await request("GET", path)).json();
export const postJson = async (path, body) => (await request("POST", path, body)).json();

// A page of the newest jobs without results and artifacts (a poll every second; getJob has
// them), as { jobs, next }; cursor: the next of the page before, for the page after it.
export function listJobs(status = "", cursor = null) {
  const params = new URLSearchParams({ view: "summary" });
  if (status) params.set("status", status);
  if (cursor) params.set("cursor", cursor);
  return getJson(`/v1/jobs?${params}`).then((b) => ({ jobs: b.jobs || [], next: b.next || null }));
}
export const listWorkers = () => getJson("/v1/workers").then((b) => b.workers);
export const getJob = (id) => getJson(`/v1/jobs/${encodeURIComponent(id)}`);
export const listModels = () => getJson("/v1/models").then((b) => (Array.isArray(b) ? b : b.models || []));
export const listExperiments = () => getJson("/v1/experiments").then((b) => (Array.isArray(b) ? b : b.experiments || []));
export const submitJob = (spec) => postJson("/v1/jobs", spec);
export const deleteJob = (id) => request("DELETE", `/v1/jobs/${encodeURIComponent(id)}`).then((r) => r.json());
export const cancelJob = (id) => postJson(`/v1/jobs/${encodeURIComponent(id)}/cancel`);

export function artifactUrl(id, name) {
  return `/v1/jobs/${encodeURIComponent(id)}/artifacts/${encodeURIComponent(name)}?format=npy`;
}

// The whole array as nested lists ({name, shape, axes, attrs, data}); the service refuses big ones.
export function getArtifactJson(id, name) {
  return getJson(`/v1/jobs/${encodeURIComponent(id)}/artifacts/${encodeURIComponent(name)}?format=json`);
}

export function getSlice(id, name, axes, at, component = 0) {
  const params = new URLSearchParams({ axes: axes.join(",") });
  if (at.length) params.set("at", at.join(","));
  if (component) params.set("component", String(component));
  return getJson(`/v1/jobs/${encodeURIComponent(id)}/artifacts/${encodeURIComponent(name)}/slice?${params}`);
}

// A motion library's trajectory whose start is nearest to state [z, x_dot, z_dot] (phase: "",
// "flight" or "single"): {index, distance, lookup_us, start, columns, rows}.
export function libraryNearest(id, state, phase = "") {
  const params = new URLSearchParams({ state: state.join(",") });
  if (phase) params.set("phase", phase);
  return getJson(`/v1/jobs/${encodeURIComponent(id)}/library/nearest?${params}`);
}

// A plain link cannot carry the Authorization header, so with a token we fetch the bytes.
export async function downloadWithToken(url, filename) {
  const blob = await (await request("GET", url)).blob();
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = filename;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
