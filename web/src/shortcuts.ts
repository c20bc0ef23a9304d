// Keyboard shortcuts of the dashboard: which key does what, and when a key is the user's typing
// rather than a command (any text field, select or editable element has the key to itself).

export type Shortcut = "pause" | "step" | "reset" | "freeze" | "help" | "close";

export const SHORTCUTS: readonly { key: string; action: Shortcut; what: string }[] = [
  { key: "Space", action: "pause", what: "pause or resume the simulation" },
  { key: "s", action: "step", what: "step by the Step field's control periods (paused only)" },
  { key: "r", action: "reset", what: "reset to the chosen scenario" },
  { key: "f", action: "freeze", what: "freeze or resume the plots" },
  { key: "?", action: "help", what: "show or hide this help" },
  { key: "Esc", action: "close", what: "close this help" },
];

export interface KeyLike {
  key: string;
  ctrlKey?: boolean;
  metaKey?: boolean;
  altKey?: boolean;
  repeat?: boolean;
}

export interface TargetLike {
  tagName?: string;
  type?: string;
  isContentEditable?: boolean;
}

const TYPING_INPUTS = new Set(["text", "search", "email", "number", "password", "tel", "url", ""]);

/** Whether a key pressed in this element belongs to it (typing, choosing) and not to the page. */
export function isTyping(t: TargetLike | null | undefined): boolean {
  if (!t) return false;
  if (t.isContentEditable) return true;
  const tag = (t.tagName ?? "").toUpperCase();
  if (tag === "TEXTAREA" || tag === "SELECT") return true;
  if (tag === "INPUT") return TYPING_INPUTS.has((t.type ?? "").toLowerCase());
  return false;
}

/** Whether space activates this element itself (a focused button or checkbox clicks on space). */
function spaceActivates(t: TargetLike | null | undefined): boolean {
  const tag = (t?.tagName ?? "").toUpperCase();
  if (tag === "BUTTON" || tag === "SUMMARY" || tag === "A") return true;
  return tag === "INPUT" && ["checkbox", "radio", "button", "submit", "range", "color", "file"].includes((t?.type ?? "").toLowerCase());
}

/** The action of a key press, or null (typing, a modifier held, a held key repeating, other keys). */
export function shortcutFor(e: KeyLike, target: TargetLike | null | undefined): Shortcut | null {
  if (e.ctrlKey || e.metaKey || e.altKey) return null;
  if (e.key === "Escape") return "close";
  if (isTyping(target) || e.repeat) return null;
  switch (e.key) {
    case " ":
      // Space on a focused control is that control's click, as everywhere on the web; it
      // must not also pause (twice: once by the click and once here).
      return spaceActivates(target) ? null : "pause";
    case "s":
    case "S":
      return "step";
    case "r":
    case "R":
      return "reset";
    case "f":
    case "F":
      return "freeze";
    case "?":
      return "help";
    default:
      return null;
  }
}
