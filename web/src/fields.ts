// An editable number with a slider, and a choice. Each shows the value the server
// acknowledged beside what the user types; an update from the server never overwrites a field
// that is being edited (focused, dragged, or changed and not yet applied).

import { h } from "./dom";
import { fmtNum, parseNumber, type NumSpec } from "./validate";

export interface NumFieldOptions {
  id: string;
  label: string;
  /** The label shown, when the group around the field already names the rest ("φ" under k_p); `label` stays its accessible name. */
  short?: string;
  title?: string;
  spec: NumSpec;
  /** Called on Enter in the number field, and on slider release unless sliderCommits is false. */
  onCommit: (value: number, field: NumField) => void;
  sliderCommits?: boolean;
  /** false: no slider (a seed, a count); its place in the row stays empty. */
  slider?: boolean;
}

export class NumField {
  readonly root: HTMLElement;
  readonly input: HTMLInputElement;
  readonly slider: HTMLInputElement;
  readonly ack: HTMLElement;
  readonly err: HTMLElement;
  server = NaN;
  dirty = false;
  private dragging = false;

  constructor(private readonly o: NumFieldOptions) {
    const s = o.spec;
    this.slider = h("input", {
      type: "range", min: s.slider[0], max: s.slider[1], step: s.step, "aria-label": `${o.label} slider`, id: `${o.id}-slider`, tabindex: -1,
    });
    this.input = h("input", { type: "text", inputmode: "decimal", id: o.id, class: "num", "aria-label": o.label, autocomplete: "off", spellcheck: "false" });
    this.ack = h("span", { class: "ack", title: "value the server acknowledged" });
    this.err = h("span", { class: "field-error", role: "alert", id: `${o.id}-error` });
    this.root = h("div", { class: "field", title: o.title ?? "" }, h("label", { for: o.id, title: o.label }, o.short ?? o.label), this.slider, this.input, this.ack, this.err);
    if (o.slider === false) this.slider.classList.add("invisible");

    this.slider.addEventListener("pointerdown", () => (this.dragging = true));
    this.slider.addEventListener("input", () => {
      this.input.value = fmtNum(Number(this.slider.value));
      this.markDirty(true);
    });
    // "change" fires on release (and on keyboard steps): the moment to apply.
    this.slider.addEventListener("change", () => {
      this.dragging = false;
      if (this.o.sliderCommits !== false) this.o.onCommit(Number(this.slider.value), this);
    });
    this.slider.addEventListener("pointerup", () => (this.dragging = false));
    this.input.addEventListener("input", () => {
      this.markDirty(true);
      const v = parseNumber(this.input.value);
      if (Number.isFinite(v)) this.slider.value = String(v);
    });
    this.input.addEventListener("keydown", (ev) => {
      if (ev.key === "Enter") {
        ev.preventDefault();
        this.o.onCommit(this.value(), this);
      } else if (ev.key === "Escape") {
        this.revert();
      }
    });
    this.input.addEventListener("blur", () => this.refreshClasses());
  }

  /** What the field holds now (NaN when it is not a number). */
  value(): number {
    return parseNumber(this.input.value);
  }

  get editing(): boolean {
    return this.dirty || this.dragging || document.activeElement === this.input;
  }

  /** The value the server holds. The field follows it unless it is being edited. */
  setServer(v: number, force = false): void {
    this.server = v;
    this.ack.textContent = fmtNum(v);
    if (force) this.dirty = false;
    if (force || !this.editing) this.show(v);
    this.refreshClasses();
  }

  show(v: number): void {
    const text = fmtNum(v);
    if (this.input.value !== text) this.input.value = text;
    this.slider.value = String(v);
  }

  revert(): void {
    this.dirty = false;
    this.show(this.server);
    this.setError(null);
    this.refreshClasses();
  }

  markDirty(d: boolean): void {
    this.dirty = d;
    this.refreshClasses();
  }

  /** A field that cannot be edited now (it follows another value). */
  setDisabled(disabled: boolean): void {
    this.input.disabled = disabled;
    this.slider.disabled = disabled;
    this.root.classList.toggle("disabled", disabled);
  }

  /** A message under the field (null clears it). */
  setError(message: string | null): void {
    this.input.classList.toggle("invalid", !!message);
    this.input.setAttribute("aria-invalid", message ? "true" : "false");
    this.err.textContent = message ?? "";
    this.root.classList.toggle("has-error", !!message);
  }

  private refreshClasses(): void {
    const v = this.value();
    this.root.classList.toggle("modified", this.dirty && !(v === this.server));
  }
}

export class ChoiceField {
  readonly root: HTMLElement;
  readonly select: HTMLSelectElement;
  readonly ack: HTMLElement;
  server = "";
  dirty = false;

  constructor(id: string, label: string, choices: readonly string[]) {
    this.select = h("select", { id, "aria-label": label }, ...choices.map((c) => h("option", { value: c }, c)));
    this.ack = h("span", { class: "ack" });
    this.root = h("div", { class: "field choice" }, h("label", { for: id }, label), this.select, this.ack);
    this.select.addEventListener("change", () => {
      this.dirty = true;
      this.root.classList.toggle("modified", this.select.value !== this.server);
    });
  }

  value(): string {
    return this.select.value;
  }

  get editing(): boolean {
    return this.dirty || document.activeElement === this.select;
  }

  setServer(v: string, force = false): void {
    this.server = v;
    this.ack.textContent = v;
    if (force) this.dirty = false;
    if (force || !this.editing) this.select.value = v;
    this.root.classList.toggle("modified", this.dirty && this.select.value !== this.server);
  }

  revert(): void {
    this.dirty = false;
    this.select.value = this.server;
    this.root.classList.remove("modified");
  }

  setError(message: string | null): void {
    this.select.classList.toggle("invalid", !!message);
  }
}
