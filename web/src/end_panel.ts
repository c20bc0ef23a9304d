// The scenario's end on the page (issue 16; PROTOCOL.md "The scenario's end"): what follows
// the schedule's last row (hold, pause or loop), chosen with a reset, and the end when it comes.

import "./workflow.css";
import { api } from "./api";
import { ErrorLine, h } from "./dom";

export const END_CHOICES = [
  { value: "hold", text: "hold: stop at the last attitude" },
  { value: "pause", text: "pause: hold, then pause" },
  { value: "loop", text: "loop: start again" },
] as const;

export class EndPanel {
  readonly root: HTMLElement;
  private readonly choice: HTMLSelectElement;
  private readonly status: HTMLElement;
  private readonly errors = new ErrorLine();
  private scenario = "";
  private duration = NaN;
  private end = "hold";

  constructor() {
    this.choice = h("select", { id: "end-choice", "aria-label": "what follows the schedule's end", title: "hold: the last row's attitude at zero surge speed, away from the walls; pause: the same, and the simulation pauses at the end; loop: the scenario starts again from its initial state" }, ...END_CHOICES.map((c) => h("option", { value: c.value }, c.text)));
    const reset = h("button", { type: "button", id: "end-reset", title: "reset the scenario with this end (kept for later resets)" }, "Reset with this end");
    reset.addEventListener("click", () => void this.reset());
    this.status = h("p", { class: "status", id: "end-status", role: "status" });
    this.root = h("section", { class: "panel end-panel", id: "end-panel" },
      h("h2", {}, "End of the schedule"),
      h("div", { class: "row" }, this.choice, reset),
      this.status, this.errors.el);
  }

  /** The resolved config (hello, reset): scenario.end and its duration. */
  setConfig(scenario: { name: string; duration?: number; end?: string }): void {
    this.scenario = scenario.name;
    this.duration = Number(scenario.duration);
    this.end = scenario.end ?? "hold";
    this.choice.value = this.end;
    this.status.textContent = `${this.scenario} ends at t = ${Number.isFinite(this.duration) ? this.duration : "?"} s, then ${this.end}`;
    this.status.classList.remove("ended");
  }

  /** The `end` event: the schedule ran out. */
  onEnd(m: Record<string, unknown>): string {
    const sp = m.setpoint as { phi_deg: number; theta_deg: number; psi_deg: number; u: number } | undefined;
    const what = String(m.end ?? this.end);
    const text = `ended at t = ${Number(m.t).toFixed(2)} s: ${what}` + (sp && what !== "loop" ? `, holding (${sp.phi_deg}, ${sp.theta_deg}, ${sp.psi_deg})° at u = ${sp.u} m/s` : "");
    this.status.textContent = `${this.scenario}: ${text}`;
    this.status.classList.add("ended");
    return text;
  }

  /** A setpoint or schedule from a client replaces the scenario's schedule: no end any more. */
  replaced(): void {
    this.status.textContent = "a setpoint or schedule replaced the scenario's: it has no end";
    this.status.classList.remove("ended");
  }

  private async reset(): Promise<void> {
    this.errors.clear();
    try {
      await api("POST", "/api/sim/reset", { scenario: this.scenario || undefined, end: this.choice.value });
    } catch (e) {
      const f = (e as { field?: string }).field;
      this.errors.show(`reset refused${f ? ` (${f})` : ""}: ${(e as Error).message}`);
    }
  }
}
