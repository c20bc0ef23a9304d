// One panel per controller with every gain of MODEL.md: sliders and numbers, the value the
// server acknowledged beside each, Apply sending all of the controller's gains at once
// (set_gains), and the server's refusal shown at the field it names.

import { ErrorLine, h } from "./dom";
import { ChoiceField, NumField } from "./fields";
import { GAIN_SPECS, validateGains, type ControllerName, type FieldError, type Gains } from "./validate";
import { CommandError } from "./connection";
import type { Ack } from "./protocol";

export class GainsPanel {
  readonly root: HTMLElement;
  private nums = new Map<string, NumField>(); // "kp[0]"
  private choices = new Map<string, ChoiceField>();
  private readonly errors = new ErrorLine();
  private readonly status: HTMLElement;
  private readonly apply: HTMLButtonElement;
  private readonly revert: HTMLButtonElement;
  private busy = false;

  constructor(
    readonly controller: ControllerName,
    private readonly send: (gains: Gains) => Promise<Ack>,
    private readonly mySession: () => string,
    // The safety net (presets_panel.ts GainsGuard): asks before far-off values, keeps the undo.
    private readonly guard?: {
      confirm: (c: ControllerName, g: Gains) => Promise<boolean>;
      applied: (c: ControllerName, before: Gains | undefined, what: string) => void;
      before: (c: ControllerName) => Gains | undefined;
    },
  ) {
    const spec = GAIN_SPECS[controller];
    const title = controller === "pid" ? "Intrinsic PID gains ((33)–(37))" : "Adaptive controller gains ((8)–(14), Table 5)";
    const groups: HTMLElement[] = [];
    for (const v of spec.vecs) {
      const rows = v.parts.map((part, i) => {
        const f = new NumField({
          id: `gain-${controller}-${v.key}-${i}`,
          label: `${v.label} ${part}`,
          short: part,
          title: `${v.key}[${i}] in ${v.unit || "1"}; valid ${v.minOpen ? "(" : "["}${v.min}, ${v.max}]`,
          spec: v,
          onCommit: () => void this.applyAll(), // Enter applies the panel
          sliderCommits: false, // sliders only stage a value here
        });
        this.nums.set(`${v.key}[${i}]`, f);
        return f.root;
      });
      groups.push(h("fieldset", { class: "gain-group" }, h("legend", {}, `${v.label}`, v.unit ? h("span", { class: "unit" }, ` [${v.unit}]`) : null), ...rows));
    }
    for (const c of spec.choices) {
      const f = new ChoiceField(`gain-${controller}-${c.key}`, c.label, c.choices);
      this.choices.set(c.key, f);
      groups.push(h("fieldset", { class: "gain-group" }, h("legend", {}, c.label), f.root));
    }
    this.apply = h("button", { type: "button", class: "primary", id: `apply-${controller}` }, "Apply all");
    this.revert = h("button", { type: "button", id: `revert-${controller}` }, "Revert");
    this.status = h("span", { class: "status", id: `gains-status-${controller}` });
    this.apply.addEventListener("click", () => void this.applyAll());
    this.revert.addEventListener("click", () => {
      for (const f of this.nums.values()) f.revert();
      for (const f of this.choices.values()) f.revert();
      this.errors.clear();
    });
    this.root = h(
      "section",
      { class: "panel gains", id: `gains-${controller}` },
      h("h2", {}, title),
      h("p", { class: "hint" }, "Sliders and fields stage values; Apply (or Enter) sends them all at once. Grey: the server's value."),
      h("div", { class: "gain-groups" }, ...groups),
      h("div", { class: "actions" }, this.apply, this.revert, this.status),
      this.errors.el,
    );
  }

  /** The server's gains (hello, ack, or a `gains` event from anyone). */
  setServer(g: Gains, force = false): void {
    for (const v of GAIN_SPECS[this.controller].vecs) {
      const arr = g[v.key];
      if (!Array.isArray(arr)) continue;
      arr.forEach((x, i) => this.nums.get(`${v.key}[${i}]`)?.setServer(x, force));
    }
    for (const c of GAIN_SPECS[this.controller].choices) {
      const val = g[c.key];
      if (typeof val === "string") this.choices.get(c.key)?.setServer(val, force);
    }
  }

  /** A change made elsewhere (another browser, a script). */
  changedBy(who: string, t: number | undefined): void {
    if (who === this.mySession()) return;
    this.status.textContent = `changed by ${who}${t !== undefined ? ` at t = ${t.toFixed(2)} s` : ""}`;
  }

  private collect(): { gains: Gains; shown: Map<string, string> } {
    const gains: Gains = {};
    const shown = new Map<string, string>();
    for (const v of GAIN_SPECS[this.controller].vecs) {
      gains[v.key] = v.parts.map((_, i) => {
        const f = this.nums.get(`${v.key}[${i}]`)!;
        shown.set(`${v.key}[${i}]`, f.input.value);
        return f.value();
      });
    }
    for (const c of GAIN_SPECS[this.controller].choices) gains[c.key] = this.choices.get(c.key)!.value();
    return { gains, shown };
  }

  private markErrors(errs: FieldError[], shown?: Map<string, string>): void {
    for (const f of this.nums.values()) f.setError(null);
    for (const f of this.choices.values()) f.setError(null);
    const lines: string[] = [];
    for (const e of errs) {
      const key = e.field.replace(/^gains\./, "");
      let msg = e.message;
      if (shown?.has(key) && /is not a number/.test(msg)) msg = msg.replace(/= NaN/, `= "${shown.get(key)}"`);
      const f = this.nums.get(key) ?? this.choices.get(key);
      f?.setError(msg);
      lines.push(msg);
    }
    if (lines.length) this.errors.show(lines.join("\n"));
    else this.errors.clear();
  }

  async applyAll(): Promise<void> {
    if (this.busy) return;
    const { gains, shown } = this.collect();
    const errs = validateGains(this.controller, gains);
    if (errs.length) {
      this.markErrors(errs, shown);
      this.status.textContent = "not sent: fix the marked fields";
      return;
    }
    this.busy = true;
    this.apply.disabled = true;
    try {
      if (this.guard && !(await this.guard.confirm(this.controller, gains))) {
        this.status.textContent = "not sent: cancelled";
        return;
      }
      this.status.textContent = "sending…";
      const before = this.guard?.before(this.controller);
      const ack = await this.send(gains);
      this.guard?.applied(this.controller, before && structuredClone(before), "Apply all");
      this.markErrors([]);
      this.setServer((ack.gains as Gains) ?? gains, true);
      this.status.textContent = `applied at t = ${(ack.t ?? 0).toFixed(2)} s`;
    } catch (e) {
      const err = e as CommandError;
      this.markErrors([{ field: err.field ?? "", message: `refused: ${err.message}` }]);
      this.status.textContent = "refused by the server; nothing changed";
    } finally {
      this.busy = false;
      this.apply.disabled = false;
    }
  }
}
