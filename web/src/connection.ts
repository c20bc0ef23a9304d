// The WebSocket to /ws: commands with ids answered by ack or error, the state stream, events.
// A dropped connection is retried with a growing delay; each new connection starts with
// `hello`, from which the page resynchronises.

import { token } from "./api";
import type { Ack, ErrorMsg, EventMsg, Hello, ServerError, ServerMsg, StateBatch } from "./protocol";

export type ConnState = "connecting" | "open" | "closed";

export class CommandError extends Error {
  readonly code: string;
  readonly field: string | null;
  constructor(e: ServerError) {
    super(e.message);
    this.code = e.code;
    this.field = e.field ?? null;
  }
}

export interface Handlers {
  hello(m: Hello): void;
  state(m: StateBatch): void;
  event(m: EventMsg): void;
  dropped(count: number): void;
  status(s: ConnState, detail: string): void;
}

const COMMAND_TIMEOUT_MS = 5000;

export class Connection {
  private ws: WebSocket | null = null;
  private nextId = 1;
  private pending = new Map<number, { resolve: (a: Ack) => void; reject: (e: Error) => void; timer: number }>();
  private retryMs = 500;
  private retryTimer = 0;
  state: ConnState = "connecting";
  session = "";
  connects = 0;

  constructor(private readonly h: Handlers) {}

  start(): void {
    this.open();
  }

  private url(): string {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    return `${scheme}://${location.host}/ws${token ? `?token=${encodeURIComponent(token)}` : ""}`;
  }

  private setState(s: ConnState, detail: string): void {
    this.state = s;
    this.h.status(s, detail);
  }

  private open(): void {
    window.clearTimeout(this.retryTimer);
    this.setState("connecting", "connecting");
    const ws = new WebSocket(this.url());
    this.ws = ws;
    ws.onmessage = (ev) => this.onMessage(ev.data as string);
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      for (const [, p] of this.pending) {
        window.clearTimeout(p.timer);
        p.reject(new CommandError({ code: "disconnected", message: "the connection dropped before the server answered", field: null }));
      }
      this.pending.clear();
      const wait = this.retryMs;
      this.retryMs = Math.min(this.retryMs * 2, 5000);
      this.setState("closed", `closed (${ev.code}${ev.reason ? " " + ev.reason : ""}); retrying in ${(wait / 1000).toFixed(1)} s`);
      this.retryTimer = window.setTimeout(() => this.open(), wait);
    };
  }

  private onMessage(text: string): void {
    let m: ServerMsg;
    try {
      m = JSON.parse(text) as ServerMsg;
    } catch {
      return;
    }
    switch (m.type) {
      case "state":
        this.h.state(m);
        break;
      case "hello":
        this.retryMs = 500;
        this.session = m.session;
        this.connects++;
        this.setState("open", `open (${m.session})`);
        this.h.hello(m);
        break;
      case "event":
        this.h.event(m);
        break;
      case "ack":
      case "error": {
        const p = this.pending.get(m.id as number);
        if (!p) return;
        this.pending.delete(m.id as number);
        window.clearTimeout(p.timer);
        if (m.type === "ack") p.resolve(m);
        else p.reject(new CommandError((m as ErrorMsg).error));
        break;
      }
      case "dropped":
        this.h.dropped(m.count);
        break;
    }
  }

  /** Sends a command; resolves with its ack, rejects with the server's error. */
  send(type: string, body: Record<string, unknown> = {}): Promise<Ack> {
    const ws = this.ws;
    if (!ws || ws.readyState !== WebSocket.OPEN || this.state !== "open") {
      return Promise.reject(new CommandError({ code: "disconnected", message: "not connected to the server; retrying", field: null }));
    }
    const id = this.nextId++;
    return new Promise<Ack>((resolve, reject) => {
      const timer = window.setTimeout(() => {
        this.pending.delete(id);
        reject(new CommandError({ code: "timeout", message: `no answer to ${type} within ${COMMAND_TIMEOUT_MS / 1000} s`, field: null }));
      }, COMMAND_TIMEOUT_MS);
      this.pending.set(id, { resolve, reject, timer });
      ws.send(JSON.stringify({ ...body, type, id }));
    });
  }

  /** Closes the socket as if the network dropped (for testing the reconnect). */
  drop(): void {
    this.ws?.close(4000, "dropped by the page");
  }
}
