// Building elements without HTML strings: the CSP (style-src 'self') forbids inline style
// attributes, and text goes in as text, never as markup.

type Attrs = Record<string, string | number | boolean | undefined>;
type Child = Node | string | null | undefined | false;

export function h<K extends keyof HTMLElementTagNameMap>(tag: K, attrs: Attrs = {}, ...children: Child[]): HTMLElementTagNameMap[K] {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === false) continue;
    if (k === "style") throw new Error("inline style attributes break the CSP; use a class");
    if (k === "class") el.className = String(v);
    else el.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children) if (c !== null && c !== undefined && c !== false) el.append(c);
  return el;
}

export function byId<T extends HTMLElement = HTMLElement>(id: string): T {
  const el = document.getElementById(id);
  if (!el) throw new Error(`#${id} is missing from index.html`);
  return el as T;
}

export function setText(el: HTMLElement, text: string): void {
  if (el.textContent !== text) el.textContent = text;
}

/** A message element that shows an error (or clears it). */
export class ErrorLine {
  readonly el = h("div", { class: "error-line", role: "alert", "aria-live": "polite" });
  show(message: string): void {
    this.el.textContent = message;
    this.el.classList.add("shown");
  }
  clear(): void {
    this.el.textContent = "";
    this.el.classList.remove("shown");
  }
}

export function fmt(x: number | null | undefined, digits = 3): string {
  if (x === null || x === undefined || !Number.isFinite(x)) return "–";
  const a = Math.abs(x);
  if (a !== 0 && (a >= 1e5 || a < 1e-3)) return x.toExponential(2);
  return Number(x.toFixed(digits)).toString();
}
