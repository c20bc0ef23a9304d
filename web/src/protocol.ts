// Message shapes of server/PROTOCOL.md (version 1), as far as the dashboard reads them.

import type { Plant } from "./plant";
import type { Gains, ScheduleRow, Smoothing } from "./validate";

export interface ServerError {
  code: string;
  message: string;
  field: string | null;
}

export interface AxisMetrics {
  defined: boolean;
  step_deg: number;
  settling_2pct_s: number | null;
  settling_5pct_s: number | null;
  rise_s: number | null;
  overshoot_pct: number | null;
  steady_state_error_deg: number;
  iae_deg_s: number;
  ise_deg2_s: number;
  itae_deg_s2: number;
}

export interface SegmentMetrics {
  index: number;
  t_start_s: number;
  t_end_s: number;
  target_deg: [number, number, number];
  settling_2pct_s: number | null;
  settling_5pct_s: number | null;
  max_overshoot_pct: number | null;
  axes: { roll: AxisMetrics; pitch: AxisMetrics; yaw: AxisMetrics };
  geodesic_iae_deg_s: number;
  geodesic_ise_deg2_s?: number;
  geodesic_itae_deg_s2?: number;
  final_error_deg: number;
  control_energy_N2m2s: number;
  peak_torque_Nm: number;
  peak_torque_axis_Nm?: number[];
  saturated_share: number;
  contact_share: number;
  samples: number;
}

export interface LiveSchedule {
  schedule_start_s: number;
  schedule: ScheduleRow[];
  smoothing: Smoothing;
}

export interface Config {
  controller: string;
  vehicle: { size: number[]; mass?: number; inertia: number[]; damping_quadratic: number[]; damping_linear: number[] };
  controllers: { torque_limit: number; rate_hz: number; pid: Gains; adaptive: Gains };
  tank: { size: number[]; center: number[]; wall_thickness: number };
  scenario: { name: string; duration: number; schedule: ScheduleRow[]; smoothing?: Smoothing };
  live?: LiveSchedule;
  /** shared/PLANT.md; absent from a server that predates it. */
  plant?: Plant;
}

export interface ColumnInfo {
  name: string;
  unit: string;
}

export interface Hello {
  type: "hello";
  protocol: number;
  session: string;
  capabilities: string[];
  config: Config;
  controller: string;
  gains: { pid: Gains; adaptive: Gains };
  schedule: LiveSchedule;
  stream_rate_hz: number;
  /** The state batch's columns, from the server's one table of sample columns. */
  columns?: ColumnInfo[];
  scenarios?: string[];
  state: { sample?: Record<string, number>; metrics?: SegmentMetrics; status?: Status };
  /** The live run's closed segments, oldest first (at most 12). */
  finished_segments?: SegmentMetrics[];
}

export interface Status {
  t: number;
  running: boolean;
  speed: number | "max";
  fault: string | null;
}

export interface StateBatch {
  type: "state";
  seq: number;
  t: number[];
  [column: string]: unknown;
  theta_hat?: number[][];
  contact: number[];
  segment: number;
  metrics: SegmentMetrics;
}

export interface EventMsg {
  type: "event";
  event: string;
  t?: number;
  by?: string;
  [k: string]: unknown;
}

export interface Ack {
  type: "ack";
  id: number;
  t?: number;
  [k: string]: unknown;
}

export interface ErrorMsg {
  type: "error";
  id: number | null;
  status?: number;
  error: ServerError;
}

export type ServerMsg = Hello | StateBatch | EventMsg | Ack | ErrorMsg | { type: "dropped"; count: number };
