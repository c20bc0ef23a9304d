// Sweep specs on the page (issue 16): a spec from the small form, checked field by field;
// a best-runs row turned back into gains or into an experiment request; summary.csv read for
// the scatter. Pure. The format is config/sweeps/README.md's.

import { fmtNum, GAIN_SPECS, type ControllerName, type FieldError, type Gains } from "./validate";

/** The spec's parameter as the page reads it (values/range; a distribution cannot be replayed). */
export interface SpecParam {
  name?: string;
  path?: string;
  paths?: string[];
  values?: unknown[];
  range?: { from: number; to: number; count: number; scale?: string };
  distribution?: Record<string, unknown>;
}

export interface SweepSpec {
  name?: string;
  scenario: string;
  controller?: string;
  set?: Record<string, unknown>;
  parameters?: SpecParam[];
  metrics?: string[];
  rank_by?: { metric: string; order: "min" | "max" }[];
  top?: number;
  [k: string]: unknown;
}

/** A result line of the summary's `best` list. */
export interface ResultLine {
  index: number;
  status: string;
  parameters: Record<string, unknown>;
  metrics: Record<string, number | null>;
}

/** One row of the form: a gain, which axis (or all), and its range. */
export interface FormParam {
  gain: string; // "kp"
  axis: number | "all";
  from: number;
  to: number;
  count: number;
  scale: "linear" | "log";
}

export interface SweepForm {
  name: string;
  scenario: string;
  controller: ControllerName;
  params: FormParam[];
}

/** Runs beyond which the form refuses (the server takes up to 1,000,000, but not from a form). */
export const FORM_MAX_RUNS = 10000;

/** Every error of the form, each naming its field and the valid range. */
export function validateForm(f: SweepForm): FieldError[] {
  const errs: FieldError[] = [];
  if (!/^[A-Za-z0-9_.-]{1,64}$/.test(f.name)) errs.push({ field: "name", message: `name = "${f.name}" is not valid; valid: 1 to 64 letters, digits, '-', '_' or '.'` });
  if (!f.params.length) errs.push({ field: "params", message: "no parameter: add at least one gain to vary" });
  let runs = 1;
  f.params.forEach((p, i) => {
    const spec = GAIN_SPECS[f.controller].vecs.find((v) => v.key === p.gain);
    const at = `params[${i}]`;
    if (!spec) {
      errs.push({ field: `${at}.gain`, message: `${at}.gain = ${p.gain} is not a ${f.controller} gain; valid: ${GAIN_SPECS[f.controller].vecs.map((v) => v.key).join(", ")}` });
      return;
    }
    if (p.axis !== "all" && !(Number.isInteger(p.axis) && p.axis >= 0 && p.axis < spec.n)) {
      errs.push({ field: `${at}.axis`, message: `${at}.axis = ${p.axis} is out of range; valid: all or 0 to ${spec.n - 1}` });
    }
    const range = `[${fmtNum(spec.min)}, ${fmtNum(spec.max)}]${spec.unit ? ` ${spec.unit}` : ""}`;
    for (const k of ["from", "to"] as const) {
      const x = p[k];
      const low = p.scale === "log" ? !(x > 0) : spec.minOpen ? !(x > spec.min) : !(x >= spec.min);
      if (!Number.isFinite(x) || low || x > spec.max) {
        errs.push({ field: `${at}.${k}`, message: `${at}.${k} = ${Number.isFinite(x) ? fmtNum(x) : "not a number"} is out of range; valid: ${p.scale === "log" ? `(0, ${fmtNum(spec.max)}] (log scale)` : range}` });
      }
    }
    if (!Number.isInteger(p.count) || p.count < 1 || p.count > 1000) {
      errs.push({ field: `${at}.count`, message: `${at}.count = ${Number.isFinite(p.count) ? p.count : "not a number"} is out of range; valid: whole number in [1, 1000]` });
    } else runs *= p.count;
  });
  if (runs > FORM_MAX_RUNS) errs.push({ field: "params", message: `${runs} runs is too many for the form; valid: at most ${FORM_MAX_RUNS} (upload a spec for more)` });
  return errs;
}

/** The spec of a valid form (ranked as the shipped grid is: most steps settled, then the slowest). */
export function specFromForm(f: SweepForm): SweepSpec {
  return {
    name: f.name,
    scenario: f.scenario,
    controller: f.controller,
    parameters: f.params.map((p) => ({
      path: `controllers.${f.controller}.${p.gain}${p.axis === "all" ? "" : `[${p.axis}]`}`,
      range: { from: p.from, to: p.to, count: p.count, ...(p.count > 1 ? { scale: p.scale } : {}) },
    })),
    rank_by: [
      { metric: "steps.settled_2pct", order: "max" },
      { metric: "steps.settling_2pct_s.max", order: "min" },
    ],
    top: 10,
  };
}

/** The runs of a spec's grid (distributions multiply by `samples`); null when it cannot tell. */
export function specRuns(s: SweepSpec): number | null {
  let n = 1;
  let drawn = false;
  for (const p of s.parameters ?? []) {
    if (p.values) n *= p.values.length;
    else if (p.range) n *= p.range.count;
    else if (p.distribution) drawn = true;
    else return null;
  }
  return drawn || s.samples !== undefined ? n * Number(s.samples ?? 1) : n;
}

/** A parameter's column name in the results (its name, else its first path). */
export function paramName(p: SpecParam): string {
  return p.name ?? p.path ?? p.paths?.[0] ?? "";
}

/** The controller a row ran with: a "controller" parameter, else the spec's, else "pid". */
export function rowController(s: SweepSpec, row: ResultLine): ControllerName {
  const c = row.parameters.controller ?? s.controller ?? "pid";
  return c === "adaptive" ? "adaptive" : "pid";
}

/**
 * Every config path a row set and its value: the spec's `set`, then each parameter's path(s)
 * with the row's value. Relative distributions record a factor, not a value: they cannot be
 * replayed and are returned in `skipped`.
 */
export function rowSettings(s: SweepSpec, row: ResultLine): { set: Map<string, unknown>; skipped: string[] } {
  const set = new Map<string, unknown>(Object.entries(s.set ?? {}));
  const skipped: string[] = [];
  for (const p of s.parameters ?? []) {
    const name = paramName(p);
    if (!(name in row.parameters)) continue;
    if (p.distribution && p.distribution.kind === "relative") {
      skipped.push(name);
      continue;
    }
    for (const path of p.paths ?? (p.path ? [p.path] : [])) set.set(path, row.parameters[name]);
  }
  set.delete("controller");
  return { set, skipped };
}

/** `controllers.pid.kd[1]` -> ["controllers.pid.kd", 1]; no index -> null. */
function splitIndex(path: string): [string, number | null] {
  const m = /^(.*)\[(\d+)\]$/.exec(path);
  return m ? [m[1], Number(m[2])] : [path, null];
}

/**
 * The controller's gains with the row's values on top of `base` (the live gains): a number on a
 * path holding several numbers sets them all, `kp[1]` one axis (the README's rule). Only the
 * keys the gains panel knows are taken; the rest of the row (plant, scenario) is left out and
 * listed in `other`.
 */
export function rowGains(s: SweepSpec, row: ResultLine, base: Gains): { controller: ControllerName; gains: Gains; changed: string[]; other: string[] } {
  const controller = rowController(s, row);
  const gains: Gains = {};
  for (const [k, v] of Object.entries(base)) gains[k] = Array.isArray(v) ? v.slice() : v;
  const changed: string[] = [];
  const other: string[] = [];
  const prefix = `controllers.${controller}.`;
  const known = new Set([...GAIN_SPECS[controller].vecs.map((v) => v.key), ...GAIN_SPECS[controller].choices.map((c) => c.key)]);
  for (const [path, value] of rowSettings(s, row).set) {
    const [bare, idx] = splitIndex(path);
    const key = bare.startsWith(prefix) ? bare.slice(prefix.length) : null;
    if (!key || !known.has(key)) {
      other.push(path);
      continue;
    }
    const cur = gains[key];
    if (typeof value === "string") gains[key] = value;
    else if (Array.isArray(cur) && idx !== null && typeof value === "number") cur[idx] = value;
    else if (Array.isArray(cur) && typeof value === "number") gains[key] = cur.map(() => value);
    else if (Array.isArray(value)) gains[key] = (value as number[]).slice();
    changed.push(path);
  }
  return { controller, gains, changed, other };
}

/**
 * The experiment request that reruns a row: the spec's scenario and controller, and every
 * setting as an override. The server wants a vector path's value whole, so a number on a
 * vector gain (or one axis of it) is expanded over `base` (the live gains of that controller).
 */
export function rowExperiment(s: SweepSpec, row: ResultLine, base: Gains): { scenario: string; controller: ControllerName; overrides: Record<string, unknown>; skipped: string[] } {
  const { controller, gains } = rowGains(s, row, base);
  const { set, skipped } = rowSettings(s, row);
  const overrides: Record<string, unknown> = {};
  const prefix = `controllers.${controller}.`;
  for (const [path, value] of set) {
    const [bare] = splitIndex(path);
    const key = bare.startsWith(prefix) ? bare.slice(prefix.length) : null;
    if (key && key in gains) overrides[bare] = gains[key];
    else overrides[path] = value;
  }
  return { scenario: s.scenario, controller, overrides, skipped };
}

/** summary.csv: the header and the rows as text cells (for the scatter, numbers per column). */
export function summaryColumns(csv: string): { header: string[]; column: (name: string) => (number | null)[]; status: string[] } {
  const lines = csv.split(/\r?\n/).filter((l) => l.length);
  const header = (lines[0] ?? "").split(",");
  const rows = lines.slice(1).map((l) => l.split(","));
  const si = header.indexOf("status");
  return {
    header,
    status: rows.map((r) => r[si] ?? ""),
    column: (name) => {
      const c = header.indexOf(name);
      return rows.map((r) => {
        const s = c >= 0 ? r[c] : undefined;
        if (s === undefined || s.trim() === "") return null;
        const x = Number(s);
        return Number.isFinite(x) ? x : null;
      });
    },
  };
}
