// Tunes (PROTOCOL.md, Tunes): the spec the Tune panel builds from its form, the `tune` events'
// fields, and the best candidate's values as the live gains route takes them. Pure.

export type TuneController = "pid" | "adaptive";

/** One gain the panel offers, with the bounds it starts from (log scale: they span decades). */
export interface GainChoice {
  key: string;
  label: string;
  min: number;
  max: number;
  tune: boolean; // ticked at first
}

export const TUNABLE_GAINS: Record<TuneController, GainChoice[]> = {
  pid: [
    { key: "kp", label: "k_p", min: 1, max: 2000, tune: true },
    { key: "kd", label: "k_d", min: 1, max: 500, tune: true },
    { key: "ki", label: "k_i", min: 0.1, max: 200, tune: false },
  ],
  adaptive: [
    { key: "kd", label: "k_d", min: 1, max: 200, tune: true },
    { key: "lambda", label: "λ", min: 1, max: 200, tune: true },
    { key: "gamma", label: "γ", min: 0.1, max: 200, tune: false },
  ],
};

/** The objective presets: the terms of the spec's `objective` (config/tunes/README.md). */
export const OBJECTIVES: Record<string, { label: string; terms: Record<string, unknown>[] }> = {
  settling: {
    label: "mean 2 % settling, not settled = 5 s",
    terms: [{ metric: "steps.settling_2pct_s", reduce: "mean", penalty: 5.0 }],
  },
  iae: { label: "IAE (geodesic, deg s)", terms: [{ metric: "run.geodesic_iae_deg_s" }] },
  settling_energy: {
    // 0.01 per N² m² s: the paper run's control energy (about 50) then weighs about as much as
    // half a second of mean settling time.
    label: "settling + 0.01 × control energy",
    terms: [
      { metric: "steps.settling_2pct_s", reduce: "mean", penalty: 5.0 },
      { metric: "run.control_energy_N2m2s", weight: 0.01 },
    ],
  },
};

export interface GainRow {
  key: string;
  min: number;
  max: number;
  perAxis: boolean;
  log: boolean;
}

export interface TuneForm {
  controller: TuneController;
  gains: GainRow[];
  scenarios: string[];
  objective: string; // a key of OBJECTIVES
  budget: number;
  seed: number;
  // A quick tune on the first seconds only: scenario.duration for every scenario, and the rows
  // of `schedule` (the live scenario's) before it, since a schedule may not outlast its scenario.
  // null keeps each scenario's own.
  duration_s: number | null;
  schedule?: readonly { t: number }[];
}

/** The tune spec of the form; the server validates it (and names a bad field as spec.<field>). */
export function buildSpec(f: TuneForm): Record<string, unknown> {
  const spec: Record<string, unknown> = {
    name: `dashboard-${f.controller}`,
    controller: f.controller,
    parameters: f.gains.map((g) => ({
      path: `controllers.${f.controller}.${g.key}`, min: g.min, max: g.max, log: g.log, per_axis: g.perAxis,
    })),
    scenarios: f.scenarios,
    objective: OBJECTIVES[f.objective]?.terms ?? [],
    optimizer: { budget: f.budget, seed: f.seed },
  };
  // One coordinate (one gain, one value for all axes): the default local method, BOBYQA, needs
  // two or more; Subplex takes one.
  if (f.gains.length === 1 && !f.gains[0].perAxis) (spec.optimizer as Record<string, unknown>).local = "LN_SBPLX";
  if (f.duration_s !== null) {
    const d = f.duration_s;
    const set: Record<string, unknown> = { "scenario.duration": d };
    if (f.schedule?.length) set["scenario.schedule"] = f.schedule.filter((r, i) => i === 0 || r.t < d);
    spec.set = set;
  }
  return spec;
}

/** The spec field a server error names ("spec.parameters[1].min") as the form's key ("kd.min"). */
export function formFieldOf(field: string | null, gains: readonly GainRow[]): string | null {
  if (!field) return null;
  const m = /^spec\.parameters\[(\d+)\](?:\.(\w+))?/.exec(field);
  if (m) {
    const g = gains[Number(m[1])];
    return g ? `${g.key}${m[2] ? `.${m[2]}` : ""}` : null;
  }
  if (field.startsWith("spec.optimizer.budget")) return "budget";
  if (field.startsWith("spec.optimizer.seed")) return "seed";
  if (field.startsWith("spec.set")) return "duration";
  if (field.startsWith("spec.scenarios")) return "scenarios";
  return null;
}

export interface TuneProgress {
  id: string;
  status: string; // queued, running, done, failed, cancelled
  done: number;
  total: number;
  best: number | null;
  evals_per_s: number;
  eta_s: number;
}

/** A `tune` event's fields, or null when it lacks them. */
export function tuneFromEvent(m: Record<string, unknown>): TuneProgress | null {
  if (typeof m.id !== "string" || typeof m.status !== "string") return null;
  const num = (x: unknown) => (typeof x === "number" && Number.isFinite(x) ? x : 0);
  const best = typeof m.best === "number" && Number.isFinite(m.best) ? m.best : null;
  return { id: m.id, status: m.status, done: num(m.done), total: num(m.total), best, evals_per_s: num(m.evals_per_s), eta_s: num(m.eta_s) };
}

export const tuneEnded = (status: string) => status !== "queued" && status !== "running";

/**
 * The best candidate's parameters ({"controllers.pid.kp": [..], ...}) as the body of
 * PUT /api/gains/{controller}: the gains under that controller, by key. Paths elsewhere (none
 * the panel makes) are left out, and listed so that the panel can say so.
 */
export function gainsOfParameters(controller: string, parameters: Record<string, unknown>): { gains: Record<string, unknown>; other: string[] } {
  const prefix = `controllers.${controller}.`;
  const gains: Record<string, unknown> = {};
  const other: string[] = [];
  for (const [path, v] of Object.entries(parameters)) {
    const key = path.startsWith(prefix) ? path.slice(prefix.length) : "";
    if (key && !key.includes(".")) gains[key] = v;
    else other.push(path);
  }
  return { gains, other };
}

/** The convergence arrays of GET /api/tunes/{id} as uPlot's data (nulls where infeasible). */
export function convergenceData(c: { n: number[]; objective: (number | null)[]; best_so_far: (number | null)[] } | null): [number[], (number | null)[], (number | null)[]] {
  if (!c) return [[], [], []];
  return [c.n, c.objective, c.best_so_far];
}
