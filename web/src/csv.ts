// CSV out (what is on screen) and in (an experiment's timeseries.csv).

import type { ColumnRing } from "./ring";

/** Samples [i0, i1) as CSV with a header of t and every column; integers stay integers. */
export function ringToCsv(ring: ColumnRing, i0: number, i1: number): string {
  const a = Math.max(0, i0);
  const b = Math.min(ring.length, i1);
  const lines: string[] = ["t," + ring.names.join(",")];
  const cells: string[] = new Array(ring.cols.length + 1);
  for (let i = a; i < b; i++) {
    const p = ring.slot(i);
    cells[0] = ring.t[p].toFixed(6);
    for (let c = 0; c < ring.cols.length; c++) {
      const v = ring.cols[c][p];
      cells[c + 1] = Number.isNaN(v) ? "" : Number.isInteger(v) ? String(v) : Number(v.toPrecision(7)).toString();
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
