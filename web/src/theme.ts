// The colour theme: the system's setting (prefers-color-scheme) unless the user chose light or
// dark with the header's toggle; the choice is kept in localStorage.

export type ThemePref = "system" | "light" | "dark";

export function resolveTheme(pref: ThemePref, systemDark: boolean): "light" | "dark" {
  return pref === "system" ? (systemDark ? "dark" : "light") : pref;
}

/** The toggle flips what is shown now; choosing what the system shows returns to "system". */
export function nextPref(pref: ThemePref, systemDark: boolean): ThemePref {
  const shown = resolveTheme(pref, systemDark);
  const other = shown === "dark" ? "light" : "dark";
  return resolveTheme("system", systemDark) === other ? "system" : other;
}

export function parsePref(v: string | null | undefined): ThemePref {
  return v === "light" || v === "dark" ? v : "system";
}
