// REST calls (PROTOCOL.md): JSON both ways, Content-Type on every PUT and POST (even empty),
// errors as {"error": {code, message, field}}.

import type { ServerError } from "./protocol";

export class ApiError extends Error {
  readonly status: number;
  readonly code: string;
  readonly field: string | null;
  constructor(status: number, e: ServerError) {
    super(e.message);
    this.status = status;
    this.code = e.code;
    this.field = e.field ?? null;
  }
}

/** The access token of a server bound off loopback, from the page's ?token=. */
export const token: string | null = new URLSearchParams(location.search).get("token");

export async function api<T = Record<string, unknown>>(method: string, path: string, body?: unknown): Promise<T> {
  const headers: Record<string, string> = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  let payload: string | undefined;
  if (method === "PUT" || method === "POST") {
    headers["Content-Type"] = "application/json";
    payload = JSON.stringify(body ?? {});
  }
  let res: Response;
  try {
    res = await fetch(path, { method, headers, body: payload, cache: "no-store" });
  } catch (e) {
    throw new ApiError(0, { code: "network", message: `the server did not answer (${(e as Error).message})`, field: null });
  }
  const text = await res.text();
  let json: unknown = null;
  try {
    json = text ? JSON.parse(text) : null;
  } catch {
    /* not JSON: a CSV or a proxy's page */
  }
  if (!res.ok) {
    const err = (json as { error?: ServerError } | null)?.error;
    throw new ApiError(res.status, err ?? { code: String(res.status), message: `${res.status} ${res.statusText}`, field: null });
  }
  return (json ?? (text as unknown)) as T;
}

export async function apiText(path: string): Promise<string> {
  const headers: Record<string, string> = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  const res = await fetch(path, { headers, cache: "no-store" });
  if (!res.ok) throw new ApiError(res.status, { code: String(res.status), message: `${res.status} ${res.statusText}`, field: null });
  return res.text();
}
