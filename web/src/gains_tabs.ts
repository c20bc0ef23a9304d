// The Tune column's gains: one tab per controller, showing the active controller's panel unless
// the user picked the other tab (to stage gains before switching); a controller switch brings
// its panel forward again.

import { h } from "./dom";
import type { ControllerName } from "./validate";

export class GainsTabs {
  readonly root: HTMLElement;
  private readonly tabs = new Map<ControllerName, HTMLButtonElement>();
  private active: ControllerName = "pid";
  private shown: ControllerName = "pid";

  constructor(private readonly panels: Record<ControllerName, HTMLElement>) {
    const names: Record<ControllerName, string> = { pid: "intrinsic PID", adaptive: "adaptive" };
    const strip = h("div", { class: "gain-tabs", role: "tablist", "aria-label": "gains of" }, h("span", { class: "lbl" }, "gains of"));
    for (const c of ["pid", "adaptive"] as ControllerName[]) {
      const b = h("button", { type: "button", role: "tab", id: `gains-tab-${c}`, "aria-controls": `gains-${c}` }, names[c], h("span", { class: "live-mark" }, ""));
      b.addEventListener("click", () => this.show(c));
      this.tabs.set(c, b);
      strip.append(b);
    }
    this.root = h("div", { class: "gains-tabbed" }, strip, panels.pid, panels.adaptive);
    this.setActive("pid");
  }

  /** The running controller (hello, a `controller` event): its tab is marked and shown. */
  setActive(c: ControllerName): void {
    this.active = c;
    for (const [k, b] of this.tabs) (b.lastChild as HTMLElement).textContent = k === c ? " · running" : "";
    this.show(c);
  }

  show(c: ControllerName): void {
    this.shown = c;
    for (const [k, b] of this.tabs) {
      b.setAttribute("aria-selected", String(k === c));
      this.panels[k].classList.toggle("hidden", k !== c);
    }
  }

  get showing(): ControllerName {
    return this.shown;
  }

  get running(): ControllerName {
    return this.active;
  }
}
