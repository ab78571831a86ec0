// What the job-kind forms (ddp, pi2) share: their elements by test id, an error line, and a
// submit that posts the subclass's spec() with the button disabled meanwhile.

import { submitJob } from "./api.js";

export class SpecForm {
  constructor(form, prefix, onSubmitted) {
    this.form = form;
    this.prefix = prefix;
    this.onSubmitted = onSubmitted;
    this.q = (id) => form.querySelector(`[data-testid=${id}]`);
    form.addEventListener("submit", (e) => { e.preventDefault(); this.submit(); });
    // a submit the browser blocks (a field it finds invalid) fires no "submit": the last
    // server error, which no longer applies, goes then too
    form.addEventListener("invalid", () => this.showError(""), true);
  }

  showError(message) {
    const line = this.q(`${this.prefix}-error`);
    line.textContent = message;
    line.hidden = !message;
  }

  async submit() {
    this.showError("");
    const button = this.q(`${this.prefix}-submit`);
    button.disabled = true;
    try {
      this.onSubmitted(await submitJob(this.spec()));
    } catch (e) {
      this.showError(e.message);
    } finally {
      button.disabled = false;
    }
  }
}
