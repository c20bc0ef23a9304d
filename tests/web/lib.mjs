// Shared by the browser tests: start the real server on a free port with the dashboard's
// build, and Debian's Chromium through playwright-core (which cannot download a browser here).

import { spawn } from "node:child_process";
import { existsSync, mkdtempSync, mkdirSync, rmSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
const require = createRequire(join(ROOT, "web", "package.json"));
const { chromium } = require("playwright-core");

/** The server binary: argv[2], else AUVTUNE_BIN, else build/auvtune. */
export function serverBinary() {
  const bin = process.argv[2] || process.env.AUVTUNE_BIN || join(ROOT, "build", "auvtune");
  if (!existsSync(bin)) throw new Error(`no server binary at ${bin}; build it or pass its path`);
  return bin;
}

export function artifactsDir() {
  const dir = process.env.AUVTUNE_WEB_ARTIFACTS || join(ROOT, "build", "web-artifacts");
  mkdirSync(dir, { recursive: true });
  return dir;
}

/** Starts `auvtune serve` on a free port; resolves with its URL once it prints it. */
export async function startServer(extraArgs = []) {
  const dist = join(ROOT, "web", "dist");
  if (!existsSync(join(dist, "index.html"))) throw new Error(`${dist}/index.html is missing; run npm run build in web/`);
  const data = mkdtempSync(join(tmpdir(), "auvtune-web-data-"));
  const proc = spawn(serverBinary(), ["serve", "--port", "0", "--data", data, "--web", dist, ...extraArgs], {
    stdio: ["ignore", "pipe", "pipe"],
  });
  let log = "";
  const url = await new Promise((resolveUrl, reject) => {
    const timer = setTimeout(() => reject(new Error(`the server did not start within 15 s:\n${log}`)), 15000);
    const onData = (d) => {
      log += d.toString();
      const m = /serving (http:\/\/[^ ]+) /.exec(log);
      if (m) {
        clearTimeout(timer);
        resolveUrl(m[1]);
      }
    };
    proc.stdout.on("data", onData);
    proc.stderr.on("data", (d) => (log += d.toString()));
    proc.on("exit", (code) => reject(new Error(`the server exited with ${code}:\n${log}`)));
  });
  return {
    url,
    proc,
    log: () => log,
    async stop() {
      if (proc.exitCode === null) {
        proc.kill("SIGTERM");
        await new Promise((r) => {
          const t = setTimeout(() => {
            proc.kill("SIGKILL");
            r();
          }, 3000);
          proc.on("exit", () => {
            clearTimeout(t);
            r();
          });
        });
      }
      rmSync(data, { recursive: true, force: true });
    },
  };
}

/** Debian's Chromium, headless, with a fresh profile; `extraArgs` appended. */
export async function launchBrowser(extraArgs = []) {
  const profile = mkdtempSync(join(tmpdir(), "auvtune-chromium-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    viewport: { width: 1600, height: 1000 },
    acceptDownloads: true,
    args: [
      "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync",
      // WebGL for the 3D view without a GPU (SwiftShader); the page still works without it.
      "--enable-unsafe-swiftshader",
      ...extraArgs,
    ],
  });
  return {
    context,
    async close() {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/** REST from the test itself (no Origin header: allowed, PROTOCOL.md). */
export async function rest(base, method, path, body) {
  const init = { method, headers: {} };
  if (method === "PUT" || method === "POST") {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body ?? {});
  }
  const res = await fetch(base + path, init);
  const text = await res.text();
  return { status: res.status, json: text ? JSON.parse(text) : null };
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** Polls `fn` until it returns a truthy value or `ms` pass; returns the last value. */
export async function until(fn, ms, every = 50) {
  const end = Date.now() + ms;
  let v;
  for (;;) {
    v = await fn();
    if (v || Date.now() > end) return v;
    await sleep(every);
  }
}

export function assert(cond, message) {
  if (!cond) throw new Error(message);
}

/** One line per check ("ok - NAME (N ms)" or "not ok - NAME: why") and the tally. */
export class Checks {
  passed = 0;
  failed = 0;
  async check(name, fn) {
    const t0 = Date.now();
    try {
      await fn();
      this.passed++;
      console.log(`ok - ${name} (${Date.now() - t0} ms)`);
    } catch (e) {
      this.failed++;
      console.log(`not ok - ${name}: ${e.message}`);
    }
  }
}

/** The same as a pair: `counts` (its passed and failed) and a bound `check(name, fn)`. */
export function checks() {
  const c = new Checks();
  return { counts: c, check: c.check.bind(c) };
}
