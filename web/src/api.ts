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

/** Sends the request; a network failure becomes an ApiError with status 0. */
async function request(method: string, path: string, body?: unknown): Promise<Response> {
  const headers: Record<string, string> = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  let payload: string | undefined;
  if (method === "PUT" || method === "POST") {
    headers["Content-Type"] = "application/json";
    payload = JSON.stringify(body ?? {});
  }
  try {
    return await fetch(path, { method, headers, body: payload, cache: "no-store" });
  } catch (e) {
    throw new ApiError(0, { code: "network", message: `the server did not answer (${(e as Error).message})`, field: null });
  }
}

/** The server's error from a failed response's body (JSON or not). */
function failure(res: Response, text: string): ApiError {
  let err: ServerError | undefined;
  try {
    err = (JSON.parse(text) as { error?: ServerError } | null)?.error;
  } catch {
    /* not JSON: a proxy's page */
  }
  return new ApiError(res.status, err ?? { code: String(res.status), message: `${res.status} ${res.statusText}`, field: null });
}

export async function api<T = Record<string, unknown>>(method: string, path: string, body?: unknown): Promise<T> {
  const res = await request(method, path, body);
  const text = await res.text();
  if (!res.ok) throw failure(res, text);
  let json: unknown = null;
  try {
    json = text ? JSON.parse(text) : null;
  } catch {
    /* not JSON: a CSV */
  }
  return (json ?? (text as unknown)) as T;
}

export async function apiText(path: string): Promise<string> {
  const res = await request("GET", path);
  const text = await res.text();
  if (!res.ok) throw failure(res, text);
  return text;
}

/** A binary answer (a PNG) with its headers; errors as for api(). */
export async function apiBlob(method: string, path: string, body?: unknown): Promise<{ blob: Blob; headers: Headers }> {
  const res = await request(method, path, body);
  if (!res.ok) throw failure(res, await res.text());
  return { blob: await res.blob(), headers: res.headers };
}
