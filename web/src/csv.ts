// CSV out (what is on screen) and in (an experiment's timeseries.csv).

import type { ColumnRing } from "./ring";

/** Samples [i0, i1) as CSV with a header of t and every column (lazy ones only once they hold
 * a number: the plant's columns appear when their part is on); integers stay integers. */
export function ringToCsv(ring: ColumnRing, i0: number, i1: number): string {
  const a = Math.max(0, i0);
  const b = Math.min(ring.length, i1);
  const used = ring.names.map((_, c) => c).filter((c) => ring.allocated(c));
  const lines: string[] = ["t," + used.map((c) => ring.names[c]).join(",")];
  const cells: string[] = new Array(used.length + 1);
  for (let i = a; i < b; i++) {
    const p = ring.slot(i);
    cells[0] = ring.t[p].toFixed(6);
    for (let k = 0; k < used.length; k++) {
      const v = ring.cols[used[k]][p];
      cells[k + 1] = Number.isNaN(v) ? "" : Number.isInteger(v) ? String(v) : Number(v.toPrecision(7)).toString();
    }
    lines.push(cells.join(","));
  }
  return lines.join("\n") + "\n";
}

/** A numeric CSV with a header row, by column name. Blank or non-numeric cells are NaN. */
export function parseCsv(text: string): Map<string, Float64Array> {
  const lines = text.split(/\r?\n/).filter((l) => l.length > 0);
  const out = new Map<string, Float64Array>();
  if (lines.length === 0) return out;
  const header = lines[0].split(",").map((h) => h.trim());
  const cols = header.map(() => new Float64Array(lines.length - 1));
  for (let r = 1; r < lines.length; r++) {
    const cells = lines[r].split(",");
    for (let c = 0; c < header.length; c++) {
      const s = cells[c];
      cols[c][r - 1] = s === undefined || s.trim() === "" ? NaN : Number(s);
    }
  }
  header.forEach((h, c) => out.set(h, cols[c]));
  return out;
}
