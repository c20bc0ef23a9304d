// Gains with a safety net (issue 16): every gain change from the page goes through GainsGuard,
// which asks before sending values more than 10x off the paper's or a torque that would
// saturate on the next step (Cancel sends nothing), and remembers the gains before the last
// Apply for Undo. The Presets panel saves, applies and deletes named gain sets on the server
// (PUT/GET/DELETE /api/presets) and applies the paper's defaults.

import "./workflow.css";
import { api } from "./api";
import { ErrorLine, h } from "./dom";
import { diffText } from "./event_log";
import { paperGains, safetyWarnings, type ControllersJson, type LiveState, type VehicleJson } from "./gains_safety";
import type { Ack } from "./protocol";
import type { ControllerName, Gains } from "./validate";

// The shipped configuration, read at build time: the paper's gains are the reference scale.
import controllersJson from "../../config/controllers.json";
import vehicleJson from "../../config/vehicle.json";

export const PAPER = paperGains(controllersJson as unknown as ControllersJson, vehicleJson as VehicleJson);

/**
 * The gains as PUT /api/gains takes them: the resolved config's provenance keys
 * (`inertia_estimate_from`, `theta_max_from`, ...) are reports, not settings, and are refused.
 */
export function sendable(g: Gains): Gains {
  return Object.fromEntries(Object.entries(g).filter(([k]) => !k.endsWith("_from")));
}

export interface GuardDeps {
  send: (controller: ControllerName, gains: Gains) => Promise<Ack>;
  liveGains: () => Record<string, Gains> | null;
  state: () => LiveState | null;
  torqueLimit: () => number;
}

export class GainsGuard {
  readonly dialog: HTMLDialogElement;
  private readonly dialogList: HTMLElement;
  private readonly dialogTitle: HTMLElement;
  private answer: ((ok: boolean) => void) | null = null;
  private undo: { controller: ControllerName; gains: Gains; what: string } | null = null;
  onUndoChange: (what: string | null) => void = () => {};

  constructor(private readonly d: GuardDeps) {
    this.dialogTitle = h("h2", {});
    this.dialogList = h("ul", { id: "gains-confirm-list" });
    const ok = h("button", { type: "button", id: "gains-confirm-ok", class: "danger" }, "Send anyway");
    const cancel = h("button", { type: "button", id: "gains-confirm-cancel", class: "primary" }, "Cancel");
    ok.addEventListener("click", () => this.close(true));
    cancel.addEventListener("click", () => this.close(false));
    this.dialog = h("dialog", { id: "gains-confirm", class: "confirm" }, this.dialogTitle, this.dialogList, h("p", { class: "hint" }, "Cancel sends nothing."), h("div", { class: "actions" }, cancel, ok));
    this.dialog.addEventListener("cancel", (e) => {
      e.preventDefault(); // Esc: the same as Cancel
      this.close(false);
    });
    document.body.append(this.dialog);
  }

  private close(ok: boolean): void {
    if (this.dialog.open) this.dialog.close();
    const a = this.answer;
    this.answer = null;
    a?.(ok);
  }

  /** true when the gains may go: nothing to warn about, or the user said so. */
  async confirm(controller: ControllerName, g: Gains): Promise<boolean> {
    const warnings = safetyWarnings(controller, g, PAPER[controller], controller === this.activeController() ? this.d.state() : null, this.d.torqueLimit(), this.d.liveGains()?.[controller]);
    if (!warnings.length) return true;
    this.close(false); // a dialog already open is a no
    this.dialogTitle.textContent = `Send these ${controller === "pid" ? "PID" : "adaptive"} gains?`;
    this.dialogList.replaceChildren(...warnings.map((w) => h("li", {}, w)));
    this.dialog.showModal();
    return new Promise((resolve) => (this.answer = resolve));
  }

  activeController: () => string = () => "pid";

  /** Called by whoever sent gains the user applied: the gains before them become the undo. */
  applied(controller: ControllerName, before: Gains | undefined, what: string): void {
    if (!before) return;
    this.undo = { controller, gains: before, what };
    this.onUndoChange(`${what} (${controller})`);
  }

  /** Checks, sends, and records the undo; returns the ack, or null when cancelled. */
  async apply(controller: ControllerName, g: Gains, what: string): Promise<Ack | null> {
    if (!(await this.confirm(controller, g))) return null;
    const before = this.d.liveGains()?.[controller];
    const ack = await this.d.send(controller, sendable(g));
    this.applied(controller, before ? structuredClone(before) : undefined, what);
    return ack;
  }

  /** Puts back the gains from before the last Apply (no confirmation: they ran before). */
  async undoLast(): Promise<string> {
    const u = this.undo;
    if (!u) return "nothing to undo";
    const now = this.d.liveGains()?.[u.controller];
    await this.d.send(u.controller, sendable(u.gains));
    this.undo = null;
    this.onUndoChange(null);
    return `undid ${u.what}: ${diffText(now, u.gains)}`;
  }
}

interface Preset {
  name: string;
  controller: ControllerName;
  gains: Gains;
  updated: string;
}

export class PresetsPanel {
  readonly root: HTMLElement;
  private readonly list: HTMLElement;
  private readonly name: HTMLInputElement;
  private readonly controller: HTMLSelectElement;
  private readonly status: HTMLElement;
  private readonly undoBtn: HTMLButtonElement;
  private readonly errors = new ErrorLine();
  presets: Preset[] = [];

  constructor(private readonly guard: GainsGuard, private readonly liveGains: () => Record<string, Gains> | null, active: () => string) {
    this.name = h("input", { type: "text", id: "preset-name", placeholder: "name", "aria-label": "preset name", maxlength: 64 });
    this.controller = h("select", { id: "preset-controller", "aria-label": "controller" }, h("option", { value: "pid" }, "PID"), h("option", { value: "adaptive" }, "adaptive"));
    const save = h("button", { type: "button", class: "primary", id: "preset-save", title: "save the live gains of this controller under the name" }, "Save live gains");
    save.addEventListener("click", () => void this.save());
    const paper = h("button", { type: "button", id: "paper-defaults", title: "the gains of config/controllers.json (Table 5), for this controller" }, "Paper defaults");
    paper.addEventListener("click", () => void this.run(async () => {
      const c = this.controller.value as ControllerName;
      const ack = await this.guard.apply(c, PAPER[c], "paper defaults");
      return ack ? `paper defaults applied to ${c} at t = ${(ack.t ?? 0).toFixed(2)} s` : "not sent: cancelled";
    }));
    this.undoBtn = h("button", { type: "button", id: "gains-undo", disabled: true, title: "put back the gains from before the last Apply" }, "Undo last Apply");
    this.undoBtn.addEventListener("click", () => void this.run(() => this.guard.undoLast()));
    guard.onUndoChange = (what) => {
      this.undoBtn.disabled = what === null;
      this.undoBtn.title = what ? `put back the gains from before: ${what}` : "nothing to undo";
    };
    this.list = h("ul", { class: "presets", id: "preset-list" });
    this.status = h("span", { class: "status", id: "preset-status" });
    this.root = h(
      "section", { class: "panel presets-panel", id: "presets-panel" },
      h("h2", {}, "Gain presets"),
      h("p", { class: "hint" }, "Named gain sets on the server, for every browser. Values over 10x off the paper's, or a torque that would saturate on the next step, ask first."),
      h("div", { class: "row" }, this.controller, this.name, save, paper, this.undoBtn),
      h("div", { class: "actions" }, this.status),
      this.errors.el,
      this.list,
    );
    this.controller.value = active() === "adaptive" ? "adaptive" : "pid";
  }

  private async run(fn: () => Promise<string>): Promise<void> {
    this.errors.clear();
    try {
      this.status.textContent = await fn();
    } catch (e) {
      const f = (e as { field?: string }).field;
      this.errors.show(`refused${f ? ` (${f})` : ""}: ${(e as Error).message}`);
      this.status.textContent = "nothing changed";
    }
  }

  async refresh(): Promise<void> {
    try {
      this.presets = (await api<{ presets: Preset[] }>("GET", "/api/presets")).presets;
      this.render();
    } catch (e) {
      this.errors.show(`presets: ${(e as Error).message}`);
    }
  }

  private async save(): Promise<void> {
    const name = this.name.value.trim();
    this.name.classList.remove("invalid");
    if (!/^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,63}$/.test(name)) {
      this.name.classList.add("invalid");
      return this.errors.show(`name = "${name}" is not valid; valid: 1 to 64 letters, digits, '-', '_' or '.', not starting with '.'`);
    }
    const c = this.controller.value as ControllerName;
    const g = this.liveGains()?.[c];
    if (!g) return this.errors.show("no live gains yet (not connected)");
    await this.run(async () => {
      await api("PUT", `/api/presets/${name}`, { controller: c, gains: g });
      await this.refresh();
      return `saved ${name} (${c})`;
    });
  }

  private render(): void {
    this.list.replaceChildren(...this.presets.map((p) => {
      const apply = h("button", { type: "button", class: "preset-apply", "data-preset": p.name }, "Apply");
      apply.addEventListener("click", () => void this.run(async () => {
        const ack = await this.guard.apply(p.controller, p.gains, `preset ${p.name}`);
        return ack ? `preset ${p.name} applied to ${p.controller} at t = ${(ack.t ?? 0).toFixed(2)} s` : "not sent: cancelled";
      }));
      const del = h("button", { type: "button", class: "icon preset-delete", "data-preset": p.name, title: "delete", "aria-label": `delete preset ${p.name}` }, "×");
      del.addEventListener("click", () => void this.run(async () => {
        await api("DELETE", `/api/presets/${p.name}`);
        await this.refresh();
        return `deleted ${p.name}`;
      }));
      const kp = p.gains.kp ?? p.gains.kd;
      return h("li", { "data-preset": p.name }, h("strong", {}, p.name), ` ${p.controller} `, h("span", { class: "dim" }, Array.isArray(kp) ? `${p.gains.kp ? "kp" : "kd"} [${kp.join(", ")}]` : ""), apply, del);
    }));
    if (!this.presets.length) this.list.append(h("li", { class: "dim" }, "none saved"));
  }
}
