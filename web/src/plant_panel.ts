// The Plant panel (shared/PLANT.md): each part of the plant beyond the paper switched on and
// off, and its numbers, applied live with `set_plant`. A part is sent whole, as the panel shows
// it, by its switch (or the actuator model), by Apply, or by Enter in one of its fields; the
// server applies it between two steps and acknowledges the resolved plant. As in the gains
// panels, each field shows the server's value beside it, a field being edited is never
// overwritten, values are checked against the server's ranges before sending, and what the
// server refuses is shown at the field its error names. The thruster layout is shown, not
// edited here (PUT /api/plant takes a new one).

import { ErrorLine, h } from "./dom";
import { ChoiceField, NumField } from "./fields";
import { CommandError } from "./connection";
import {
  describeAllocation, disturbanceOn, getPath, PART_SPECS, PULSE_CELLS, setPath, THRUSTER_COLORS, validatePart,
  WAVE_AXES, WAVE_CELLS, type PartKey, type PartSpec, type Plant, type Pulse, type Wave,
} from "./plant";
import { fmtNum, parseNumber, type FieldError } from "./validate";
import type { Ack } from "./protocol";

export type SendPlant = (plant: Partial<Record<PartKey, unknown>>) => Promise<Ack>;

const fieldId = (part: string, key: string) => `plant-${part}-${key.replace(/[.[\]]+/g, "-").replace(/-$/, "")}`;

/** An editable table of rows (pulses, waves): cells are text inputs, staged until applied. */
class RowTable<R> {
  readonly el: HTMLTableElement;
  readonly body: HTMLTableSectionElement;
  dirty = false;

  constructor(
    id: string,
    headers: string[],
    private readonly cells: (row: R) => HTMLElement[],
    private readonly read: (tr: HTMLTableRowElement) => R,
    private readonly onChange: () => void,
  ) {
    this.body = h("tbody");
    this.el = h("table", { class: "grid plant-rows", id }, h("thead", {}, h("tr", {}, ...[...headers, ""].map((x) => h("th", {}, x)))), this.body);
    this.body.addEventListener("input", () => this.touch());
    this.body.addEventListener("change", () => this.touch());
  }

  private touch(): void {
    this.dirty = true;
    this.onChange();
  }

  get editing(): boolean {
    return this.dirty || this.el.contains(document.activeElement);
  }

  setRows(rows: readonly R[]): void {
    this.body.replaceChildren();
    for (const r of rows) this.add(r, false);
    this.dirty = false;
  }

  add(r: R, touch = true): void {
    const tr = h("tr");
    for (const c of this.cells(r)) tr.append(h("td", {}, c));
    const del = h("button", { type: "button", class: "icon", title: "remove this row", "aria-label": "remove row" }, "×");
    del.addEventListener("click", () => {
      tr.remove();
      this.touch();
    });
    tr.append(h("td", {}, del));
    this.body.append(tr);
    if (touch) this.touch();
  }

  rows(): R[] {
    return Array.from(this.body.rows).map((tr) => this.read(tr));
  }

  /** Marks the cell `key` of row i (null clears every mark). */
  mark(i: number | null, key?: string): void {
    if (i === null) {
      for (const c of Array.from(this.body.querySelectorAll(".invalid"))) c.classList.remove("invalid");
      return;
    }
    this.body.rows[i]?.querySelector(`[data-key="${key}"]`)?.classList.add("invalid");
  }
}

const cellInput = (key: string, value: number, label: string) =>
  h("input", { type: "text", inputmode: "decimal", class: "num cell", "data-key": key, value: fmtNum(value), "aria-label": label, autocomplete: "off" });

const cellNum = (tr: HTMLTableRowElement, key: string) => parseNumber(tr.querySelector<HTMLInputElement>(`[data-key="${key}"]`)!.value);

/** One part of the plant: its switch, fields, actions, status and errors. */
class PartBox {
  readonly root: HTMLElement;
  readonly nums = new Map<string, NumField>(); // "r_B_m[1]", "gauss_markov.tau_s"
  readonly enabled: HTMLInputElement | null = null;
  readonly state: HTMLElement;
  readonly status: HTMLElement;
  readonly errors = new ErrorLine();
  readonly body: HTMLElement;
  readonly applyBtn: HTMLButtonElement;
  server: Record<string, unknown> | null = null;
  busy = false;

  constructor(readonly spec: PartSpec, onApply: () => void, onRevert: () => void) {
    const k = spec.key;
    this.state = h("span", { class: "part-state", id: `plant-${k}-state` });
    const legend = h("legend", {});
    if (spec.hasEnabled) {
      this.enabled = h("input", { type: "checkbox", id: `plant-${k}-enabled`, "aria-label": `${spec.title} on` });
      legend.append(h("label", { for: `plant-${k}-enabled` }, this.enabled, ` ${spec.title}`));
    } else {
      legend.append(spec.title);
    }
    legend.append(" ", this.state);
    this.body = h("div", { class: "part-body" });
    for (const n of spec.nums) {
      const keys = n.parts ? n.parts.map((p, i) => [`${n.path}[${i}]`, `${n.label} ${p}`] as const) : [[n.path, n.label] as const];
      for (const [key, label] of keys) {
        const range = n.rangeText ?? `${n.minOpen ? "(" : "["}${fmtNum(n.min)}, ${fmtNum(n.max)}]`;
        const f = new NumField({
          id: fieldId(k, key),
          label: n.unit ? `${label} [${n.unitLabel ?? n.unit}]` : label,
          title: `plant.${k}.${key}${n.title ? `: ${n.title}` : ""}; valid ${n.whole ? "whole number in " : ""}${range} ${n.unit}`.trim(),
          spec: n,
          onCommit: onApply,
          sliderCommits: false,
          slider: !key.endsWith("seed"),
        });
        this.nums.set(key, f);
        this.body.append(f.root);
      }
    }
    this.applyBtn = h("button", { type: "button", class: "primary", id: `plant-apply-${k}` }, "Apply");
    this.applyBtn.addEventListener("click", onApply);
    const revert = h("button", { type: "button", id: `plant-revert-${k}` }, "Revert");
    revert.addEventListener("click", onRevert);
    this.status = h("span", { class: "status", id: `plant-status-${k}` });
    this.root = h(
      "fieldset", { class: "plant-part", id: `plant-${k}` },
      legend,
      h("p", { class: "hint" }, spec.hint),
      this.body,
      h("div", { class: "actions" }, this.applyBtn, revert, this.status),
      this.errors.el,
    );
  }

  /** The numbers as shown, as a part object (vectors whole). */
  collect(out: Record<string, unknown>): Map<string, string> {
    const shown = new Map<string, string>();
    for (const n of this.spec.nums) {
      if (n.parts) {
        setPath(out, n.path, n.parts.map((_, i) => {
          const f = this.nums.get(`${n.path}[${i}]`)!;
          shown.set(`${n.path}[${i}]`, f.input.value);
          return f.value();
        }));
      } else {
        const f = this.nums.get(n.path)!;
        if (f.input.disabled) continue; // follows another value (B while it follows the weight)
        shown.set(n.path, f.input.value);
        setPath(out, n.path, f.value());
      }
    }
    if (this.enabled) out.enabled = this.enabled.checked;
    return shown;
  }

  setServer(part: Record<string, unknown>, force: boolean): void {
    this.server = part;
    for (const n of this.spec.nums) {
      const v = getPath(part, n.path);
      if (n.parts && Array.isArray(v)) v.forEach((x, i) => this.nums.get(`${n.path}[${i}]`)?.setServer(Number(x), force));
      else if (typeof v === "number") this.nums.get(n.path)?.setServer(v, force);
    }
    // A switch applies at once, so it is never "being edited": it shows the server's state
    // except while its own change is on the way.
    if (this.enabled && (force || !this.busy)) this.enabled.checked = !!part.enabled;
  }

  clearErrors(): void {
    for (const f of this.nums.values()) f.setError(null);
    this.errors.clear();
  }
}

export class PlantPanel {
  readonly root: HTMLElement;
  readonly parts = new Map<PartKey, PartBox>();
  private plant: Plant | null = null;
  private readonly buoyancyFrom: ChoiceField;
  private readonly model: ChoiceField;
  private readonly pulses: RowTable<Pulse>;
  private readonly waves: RowTable<Wave>;
  private readonly layout: HTMLTableSectionElement;
  private readonly allocation: HTMLElement;
  /** The vehicle's weight M g (N), which B follows while buoyancy_from is "vehicle". */
  weightN = NaN;
  private readonly changed: HTMLElement;
  /** Called with the resolved plant whenever it changes here (ack) or anywhere (event). */
  onPlant: (p: Plant) => void = () => {};

  constructor(
    private readonly send: SendPlant,
    private readonly mySession: () => string,
    private readonly now: () => number,
  ) {
    for (const spec of PART_SPECS) {
      const box = new PartBox(spec, () => void this.apply(spec.key), () => this.revert(spec.key));
      box.enabled?.addEventListener("change", () => void this.apply(spec.key));
      this.parts.set(spec.key, box);
    }
    // Hydrostatics: the buoyancy follows the weight unless set.
    const hydro = this.parts.get("hydrostatics")!;
    this.buoyancyFrom = new ChoiceField("plant-hydrostatics-buoyancy_from", "B from", ["vehicle", "explicit"]);
    this.buoyancyFrom.root.title = "vehicle: B is the weight M g (neutral); explicit: the number below";
    this.buoyancyFrom.select.addEventListener("change", () => this.syncBuoyancy());
    hydro.body.prepend(this.buoyancyFrom.root);
    // Disturbance: pulses and waves.
    const dist = this.parts.get("disturbance")!;
    this.pulses = new RowTable<Pulse>(
      "plant-pulses", ["t_start [s]", "t_end [s]", "τx", "τy", "τz [N m]"],
      (p) => PULSE_CELLS.map((c, i) => cellInput(c.key, i < 2 ? (i ? p.t_end : p.t_start) : p.torque_Nm[i - 2], c.label)),
      (tr) => ({ t_start: cellNum(tr, "t_start"), t_end: cellNum(tr, "t_end"), torque_Nm: [0, 1, 2].map((i) => cellNum(tr, `torque_Nm[${i}]`)) as Pulse["torque_Nm"] }),
      () => this.modified("disturbance"),
    );
    this.waves = new RowTable<Wave>(
      "plant-waves", ["axis", "amplitude [N m]", "frequency [Hz]", "phase [deg]"],
      (w) => {
        const axis = h("select", { class: "cell", "data-key": "axis", "aria-label": "axis" }, ...WAVE_AXES.map((a, i) => h("option", { value: String(i) }, a)));
        axis.value = String(w.axis);
        return [axis, ...WAVE_CELLS.map((c) => cellInput(c.key, (w as unknown as Record<string, number>)[c.key], c.label))];
      },
      (tr) => ({
        axis: Number(tr.querySelector<HTMLSelectElement>('[data-key="axis"]')!.value),
        amplitude_Nm: cellNum(tr, "amplitude_Nm"), frequency_hz: cellNum(tr, "frequency_hz"), phase_deg: cellNum(tr, "phase_deg"),
      }),
      () => this.modified("disturbance"),
    );
    const addPulse = h("button", { type: "button", id: "plant-pulse-add", title: "a 0.2 s pulse of 5 N m in pitch, 1 s from now" }, "Add pulse");
    addPulse.addEventListener("click", () => {
      const t = Math.ceil((this.now() + 1) * 10) / 10;
      this.pulses.add({ t_start: t, t_end: Math.round((t + 0.2) * 10) / 10, torque_Nm: [0, 5, 0] });
    });
    const kick = h("button", { type: "button", id: "plant-kick", title: "apply at once a 0.2 s pulse starting 0.25 s from now, of the last row's torque (else 5 N m in pitch); the other rows as shown" }, "Kick now");
    kick.addEventListener("click", () => {
      const rows = this.pulses.rows();
      const last = rows.at(-1);
      const torque = last && last.torque_Nm.every(Number.isFinite) ? last.torque_Nm : ([0, 5, 0] as Pulse["torque_Nm"]);
      const t = Math.round((this.now() + 0.25) * 1000) / 1000;
      this.pulses.add({ t_start: t, t_end: Math.round((t + 0.2) * 1000) / 1000, torque_Nm: [...torque] as Pulse["torque_Nm"] });
      void this.apply("disturbance");
    });
    const addWave = h("button", { type: "button", id: "plant-wave-add" }, "Add wave");
    addWave.addEventListener("click", () => this.waves.add({ axis: 1, amplitude_Nm: 1, frequency_hz: 0.2, phase_deg: 0 }));
    const clear = h("button", { type: "button", id: "plant-disturbance-clear", title: "bias 0, no pulses, no waves, σ 0: the disturbance off" }, "Switch off");
    clear.addEventListener("click", () => void this.clearDisturbance());
    dist.body.append(
      h("h3", {}, "Pulses"), h("div", { class: "table-wrap short" }, this.pulses.el),
      h("h3", {}, "Waves"), h("div", { class: "table-wrap short" }, this.waves.el),
      h("div", { class: "row" }, addPulse, kick, addWave, clear),
    );
    // Actuators: the model, and the layout as a table.
    const act = this.parts.get("actuators")!;
    this.model = new ChoiceField("plant-actuators-model", "model", ["torque_box", "thrusters"]);
    this.model.select.addEventListener("change", () => void this.apply("actuators"));
    act.body.prepend(this.model.root);
    this.layout = h("tbody");
    this.allocation = h("p", { class: "hint", id: "plant-allocation" });
    act.body.append(
      h("h3", {}, "Thruster layout (body frame; read-only here)"),
      h("div", { class: "table-wrap" }, h("table", { class: "grid", id: "plant-thrusters" },
        h("thead", {}, h("tr", {}, ...["#", "position [m]", "direction", "min [N]", "max [N]", "T [s]"].map((x) => h("th", {}, x)))),
        this.layout)),
      this.allocation,
    );
    this.changed = h("span", { class: "status", id: "plant-changed" });
    const boxes = [...this.parts.values()].map((b) => b.root);
    this.root = h(
      "section", { class: "panel plant", id: "plant-panel" },
      h("h2", {}, "Plant (shared/PLANT.md) ", this.changed),
      h("p", { class: "hint" }, "Each part is applied on its own, as shown: its switch, Apply, or Enter in a field. Sliders stage values. Grey: the server's value."),
      h("div", { class: "plant-parts" }, ...boxes),
    );
  }

  /** The server's plant (hello, a plant event, an ack). `force`: the part just applied here. */
  setServer(p: Plant, force: PartKey | null = null): void {
    this.plant = p;
    for (const [k, box] of this.parts) box.setServer(p[k] as unknown as Record<string, unknown>, force === k);
    const hy = p.hydrostatics;
    this.buoyancyFrom.setServer(hy.buoyancy_from, force === "hydrostatics");
    this.syncBuoyancy();
    if (force === "disturbance" || !this.pulses.editing) this.pulses.setRows(p.disturbance.pulses);
    if (force === "disturbance" || !this.waves.editing) this.waves.setRows(p.disturbance.wave);
    // Like a switch: applied at once, so it follows the server unless its change is on the way.
    this.model.setServer(p.actuators.model, force === "actuators" || !this.parts.get("actuators")!.busy);
    this.layout.replaceChildren(...p.actuators.thrusters.map((t, i) => {
      const sw = h("span", { class: "swatch" });
      sw.style.borderTopColor = THRUSTER_COLORS[i % THRUSTER_COLORS.length];
      const v = (a: number[]) => a.map((x) => fmtNum(Number(x.toFixed(3)))).join(", ");
      return h("tr", {}, h("td", {}, sw, ` f${i + 1}`), h("td", {}, v(t.position_m)), h("td", {}, v(t.direction)),
        h("td", {}, fmtNum(t.min_N)), h("td", {}, fmtNum(t.max_N)), h("td", {}, fmtNum(t.time_constant_s)));
    }));
    this.allocation.textContent = describeAllocation(p.actuators.allocation);
    this.parts.get("actuators")!.nums.get("torque_limit_Nm")!.root.classList.toggle("dim-field", p.actuators.model === "thrusters");
    this.showStates();
  }

  private showStates(): void {
    const p = this.plant;
    if (!p) return;
    const on: Record<PartKey, boolean | string> = {
      hydrostatics: p.hydrostatics.enabled, added_mass: p.added_mass.enabled, current: p.current.enabled,
      disturbance: disturbanceOn(p.disturbance), sensors: p.sensors.enabled,
      actuators: p.actuators.model === "thrusters" ? `${p.actuators.thrusters.length} thrusters` : "torque box",
    };
    for (const [k, box] of this.parts) {
      const v = on[k];
      box.state.textContent = typeof v === "string" ? v : v ? "on" : "off";
      box.state.classList.toggle("on", v === true || (k === "actuators" && p.actuators.model === "thrusters"));
      box.root.classList.toggle("off", v === false);
    }
  }

  /** B follows the weight while buoyancy_from is "vehicle": the field shows it, disabled. */
  private syncBuoyancy(): void {
    const f = this.parts.get("hydrostatics")!.nums.get("buoyancy_N")!;
    const follows = this.buoyancyFrom.value() === "vehicle";
    f.setDisabled(follows);
    if (follows && this.plant) {
      const p = this.plant.hydrostatics;
      f.setServer(p.buoyancy_N, true);
      if (p.buoyancy_from !== "vehicle" && Number.isFinite(this.weightN)) f.show(this.weightN); // what it will be
    }
  }

  private modified(k: PartKey): void {
    this.parts.get(k)!.status.textContent = "modified: Apply sends it";
  }

  /** Another session changed the plant. */
  changedBy(who: string, t: number | undefined): void {
    if (who === this.mySession()) return;
    this.changed.textContent = `changed by ${who}${t !== undefined ? ` at t = ${t.toFixed(2)} s` : ""}`;
  }

  private collect(k: PartKey): { part: Record<string, unknown>; shown: Map<string, string> } {
    const box = this.parts.get(k)!;
    const part: Record<string, unknown> = {};
    const shown = box.collect(part);
    if (k === "hydrostatics") part.buoyancy_from = this.buoyancyFrom.value();
    if (k === "disturbance") {
      part.pulses = this.pulses.rows();
      part.wave = this.waves.rows();
    }
    if (k === "actuators") part.model = this.model.value();
    return { part, shown };
  }

  private markErrors(k: PartKey, errs: FieldError[], shown?: Map<string, string>): void {
    const box = this.parts.get(k)!;
    box.clearErrors();
    this.pulses.mark(null);
    this.waves.mark(null);
    this.buoyancyFrom.setError(null);
    this.model.setError(null);
    const lines: string[] = [];
    for (const e of errs) {
      const key = e.field.replace(new RegExp(`^plant\\.${k}\\.`), "");
      let msg = e.message;
      if (shown?.has(key) && /is not a number/.test(msg)) msg = msg.replace(/= (NaN|null)/, `= "${shown.get(key)}"`);
      const row = /^(pulses|wave)\[(\d+)\]\.(.+)$/.exec(key);
      if (row) (row[1] === "pulses" ? this.pulses : this.waves).mark(Number(row[2]), row[3]);
      else if (key === "buoyancy_from") this.buoyancyFrom.setError(msg);
      else if (key === "model") this.model.setError(msg);
      else box.nums.get(key)?.setError(msg);
      lines.push(msg);
    }
    if (lines.length) box.errors.show(lines.join("\n"));
  }

  /** Sends part k as shown. */
  async apply(k: PartKey, override?: Record<string, unknown>): Promise<void> {
    const box = this.parts.get(k)!;
    if (box.busy) return;
    const { part, shown } = override ? { part: override, shown: undefined } : this.collect(k);
    const errs = validatePart(k, part);
    if (errs.length) {
      this.markErrors(k, errs, shown);
      box.status.textContent = "not sent: fix the marked fields";
      this.restoreSwitches(k);
      return;
    }
    box.busy = true;
    box.applyBtn.disabled = true;
    box.status.textContent = "sending…";
    try {
      const ack = await this.send({ [k]: part });
      this.markErrors(k, []);
      const p = ack.plant as Plant | undefined;
      if (p) {
        this.pulses.dirty = this.pulses.dirty && k !== "disturbance";
        this.waves.dirty = this.waves.dirty && k !== "disturbance";
        this.setServer(p, k);
        this.onPlant(p);
      }
      box.status.textContent = `applied at t = ${(ack.t ?? 0).toFixed(2)} s`;
    } catch (e) {
      const err = e as CommandError;
      this.markErrors(k, [{ field: err.field ?? "", message: `refused: ${err.message}` }], shown);
      box.status.textContent = "refused by the server; nothing changed";
      this.restoreSwitches(k);
    } finally {
      box.busy = false;
      box.applyBtn.disabled = false;
    }
  }

  /** A switch that was not applied shows the server's state again. */
  private restoreSwitches(k: PartKey): void {
    const box = this.parts.get(k)!;
    if (box.enabled && box.server) box.enabled.checked = !!box.server.enabled;
    if (k === "actuators" && this.plant) this.model.setServer(this.plant.actuators.model, true);
  }

  private revert(k: PartKey): void {
    const box = this.parts.get(k)!;
    for (const f of box.nums.values()) f.revert();
    box.clearErrors();
    box.status.textContent = "";
    if (!this.plant) return;
    if (k === "hydrostatics") {
      this.buoyancyFrom.revert();
      this.syncBuoyancy();
    }
    if (k === "disturbance") {
      this.pulses.setRows(this.plant.disturbance.pulses);
      this.waves.setRows(this.plant.disturbance.wave);
      this.pulses.mark(null);
    }
    if (k === "actuators") this.model.revert();
    this.restoreSwitches(k);
  }

  private async clearDisturbance(): Promise<void> {
    const rnd = this.plant?.disturbance.random ?? { tau_s: 10, seed: 1 };
    await this.apply("disturbance", { bias_Nm: [0, 0, 0], pulses: [], wave: [], random: { ...rnd, sigma_Nm: 0 } });
  }

}
