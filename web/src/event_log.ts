// The event log (issue 16): consecutive contact events as one line with their count and
// duration (a vehicle pinned on a wall makes one every 10 to 20 ms), gain and setpoint changes
// with their old and new values, and filters by kind. LogModel is the pure part; EventLog draws it.

import "./workflow.css";
import { h } from "./dom";

export type LogKind = "contact" | "gains" | "setpoint" | "run" | "jobs" | "system";

export const LOG_KINDS: readonly { kind: LogKind; label: string }[] = [
  { kind: "gains", label: "gains & presets" },
  { kind: "setpoint", label: "setpoints, schedule, end" },
  { kind: "run", label: "run control" },
  { kind: "contact", label: "contacts" },
  { kind: "jobs", label: "experiments, sweeps, tunes" },
  { kind: "system", label: "connection, faults" },
];

export interface LogLine {
  id: number;
  kind: LogKind;
  level: "" | "warn" | "bad";
  text: string;
  wall: Date;
  // A contact group: how many begin/end events, and the sim times of the first and the last.
  contacts?: { begins: number; ends: number; t0: number; t1: number };
}

/** "contact ×12 (6 begin, 6 end) over 0.180 s from t = 67.10 s" */
export function contactText(c: NonNullable<LogLine["contacts"]>): string {
  const n = c.begins + c.ends;
  if (n === 1) return `contact ${c.begins ? "begin" : "end"} at t = ${c.t0.toFixed(2)} s`;
  return `contact ×${n} (${c.begins} begin, ${c.ends} end) over ${(c.t1 - c.t0).toFixed(3)} s from t = ${c.t0.toFixed(2)} s`;
}

/** Old -> new, only the keys that changed: "kp [60, 60, 45] → [120, 60, 45]". */
export function diffText(before: Record<string, unknown> | null | undefined, after: Record<string, unknown>): string {
  const show = (v: unknown) => (Array.isArray(v) ? `[${v.map((x) => (typeof x === "number" ? Number(x.toPrecision(6)) : x)).join(", ")}]` : String(v));
  const parts: string[] = [];
  for (const [k, v] of Object.entries(after)) {
    const old = before?.[k];
    if (old !== undefined && show(old) === show(v)) continue;
    parts.push(old === undefined ? `${k} ${show(v)}` : `${k} ${show(old)} → ${show(v)}`);
  }
  return parts.length ? parts.join(", ") : "no value changed";
}

export class LogModel {
  lines: LogLine[] = []; // newest last
  private nextId = 1;
  constructor(readonly max = 200) {}

  add(kind: LogKind, text: string, level: LogLine["level"] = ""): LogLine {
    const line: LogLine = { id: this.nextId++, kind, level, text, wall: new Date() };
    this.lines.push(line);
    if (this.lines.length > this.max) this.lines.shift();
    return line;
  }

  /** A contact begin or end: merged into the last line when that is a contact group too. */
  contact(begin: boolean, t: number): LogLine {
    const last = this.lines.at(-1);
    if (last?.contacts) {
      if (begin) last.contacts.begins++;
      else last.contacts.ends++;
      last.contacts.t1 = t;
      last.text = contactText(last.contacts);
      last.wall = new Date();
      return last;
    }
    const c = { begins: begin ? 1 : 0, ends: begin ? 0 : 1, t0: t, t1: t };
    const line = this.add("contact", contactText(c), "warn");
    line.contacts = c;
    return line;
  }
}

export class EventLog {
  readonly root: HTMLElement;
  private readonly list: HTMLOListElement;
  readonly model = new LogModel();
  private readonly shown = new Set<LogKind>(LOG_KINDS.map((k) => k.kind));
  private readonly items = new Map<number, HTMLLIElement>();

  constructor() {
    this.list = h("ol", { class: "events", id: "event-log" });
    const filters = h("div", { class: "row log-filters", id: "event-filters", role: "group", "aria-label": "show events of kind" },
      ...LOG_KINDS.map(({ kind, label }) => {
        const cb = h("input", { type: "checkbox", id: `log-show-${kind}`, "data-kind": kind });
        cb.checked = true;
        cb.addEventListener("change", () => {
          if (cb.checked) this.shown.add(kind);
          else this.shown.delete(kind);
          this.redraw();
        });
        return h("label", { for: `log-show-${kind}` }, cb, ` ${label}`);
      }));
    this.root = h("section", { class: "panel events-panel", id: "events-panel" }, h("h2", {}, "Events"), filters, this.list);
  }

  /** A line of `kind` (the old signature's second argument was the level; it still is when a level is given). */
  add(text: string, level: LogLine["level"] = "", kind: LogKind = "system"): void {
    this.show(this.model.add(kind, text, level));
  }

  contact(begin: boolean, t: number): void {
    this.show(this.model.contact(begin, t));
  }

  private show(line: LogLine): void {
    let li = this.items.get(line.id);
    if (!li) {
      li = h("li", { "data-kind": line.kind, "data-line": line.id });
      this.items.set(line.id, li);
      this.list.prepend(li);
    }
    li.className = line.level;
    li.classList.toggle("hidden", !this.shown.has(line.kind));
    li.replaceChildren(h("time", {}, line.wall.toLocaleTimeString()), " ", line.text);
    // The model dropped its oldest lines: so does the list.
    const keep = new Set(this.model.lines.map((l) => l.id));
    for (const [id, el] of this.items) {
      if (!keep.has(id)) {
        el.remove();
        this.items.delete(id);
      }
    }
  }

  private redraw(): void {
    for (const l of this.model.lines) this.items.get(l.id)?.classList.toggle("hidden", !this.shown.has(l.kind));
  }
}
