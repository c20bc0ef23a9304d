// auvtune's Foxglove WebSocket endpoint (/foxglove, issue 15) driven by Foxglove's own client:
// @foxglove/ws-protocol's FoxgloveClient over the `ws` package, against `auvtune serve`.
//   - serverInfo (capabilities, encodings, name, session id) and the advertised channels and
//     services, their schemas JSON Schema documents of type object;
//   - 2 s and more of /auv/state decoded: timestamps that advance with the simulated time (the
//     message's own "t"), 100 Hz by default, time frames that keep up; /tf's two frames; /scene;
//   - parameters: read, set (seen in GET /api/config), a refused value that changes nothing and
//     is answered with the current value, changes by REST (a gain, the setpoint) pushed to
//     subscribers;
//   - services: pause, step (the time moves by exactly the steps), a refused step, reset (a new
//     session id), snapshot (a PNG in the answer or a file);
//   - the guards: a foreign Origin refused and one given with --allow-origin accepted, the
//     subprotocol required, the token required off loopback and accepted in the URL query.
//
// Usage: node check_foxglove_ws.mjs AUVTUNE_BINARY (node's test runner; tests/CMakeLists.txt).
import { after, test } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

import WebSocket from "ws";
import wsProtocol from "@foxglove/ws-protocol";

const { FoxgloveClient } = wsProtocol;
const binary = process.argv[2];
if (!binary) {
  console.error("usage: node check_foxglove_ws.mjs AUVTUNE_BINARY");
  process.exit(2);
}
const work = mkdtempSync(join(tmpdir(), "auvtune-foxglove-"));
const servers = [];
// The servers' pipes would keep node running: they are stopped once the tests are done.
after(() => {
  for (const s of servers) s.kill("SIGTERM");
});
process.on("exit", () => {
  for (const s of servers) s.kill("SIGKILL");
  rmSync(work, { recursive: true, force: true });
});

const TOPICS = {
  "/auv/state": "auvtune.State",
  "/auv/setpoint": "auvtune.Setpoint",
  "/auv/metrics": "auvtune.SegmentMetrics",
  "/auv/theta_hat": "auvtune.ThetaHat",
  "/auv/thrusters": "auvtune.Thrusters",
  "/auv/events": "foxglove.Log",
  "/tf": "foxglove.FrameTransform",
  "/scene": "foxglove.SceneUpdate",
};
const decoder = new TextDecoder();

/** `auvtune serve` on a free port; resolves with {port, token} once it prints them. */
function startServer(args = []) {
  const data = mkdtempSync(join(work, "data-"));
  const proc = spawn(binary, ["serve", "--port", "0", "--data", data, ...args], { stdio: ["ignore", "pipe", "pipe"] });
  servers.push(proc);
  let out = "";
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`the server did not start in 15 s:\n${out}`)), 15000);
    proc.stdout.on("data", (d) => {
      out += d;
      const m = /serving http:\/\/\S+:(\d+)/.exec(out);
      if (m) {
        clearTimeout(timer);
        const t = /access token \(also in .*\): ([0-9a-f]+)/.exec(out);
        resolve({ proc, port: Number(m[1]), token: t ? t[1] : null });
      }
    });
    proc.stderr.on("data", (d) => (out += d));
    proc.on("exit", (code) => reject(new Error(`the server exited with ${code}:\n${out}`)));
  });
}

async function rest(port, method, path, body) {
  const res = await fetch(`http://127.0.0.1:${port}${path}`, {
    method,
    headers: body === undefined ? {} : { "Content-Type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  return { status: res.status, body: await res.json() };
}

/**
 * A FoxgloveClient on a `ws` socket, with every event it emits kept in order, and a way to wait
 * for the next one that matches.
 */
function connect(url, options = {}) {
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], options);
  const client = new FoxgloveClient({ ws });
  const events = [];
  const waiters = [];
  const record = (kind) => (value) => {
    events.push({ kind, value });
    for (const w of [...waiters]) {
      if (w.kind === kind && w.pred(value)) {
        waiters.splice(waiters.indexOf(w), 1);
        clearTimeout(w.timer);
        w.resolve(value);
      }
    }
  };
  for (const kind of ["open", "serverInfo", "status", "advertise", "advertiseServices", "parameterValues",
                      "message", "time", "serviceCallResponse", "serviceCallFailure", "close", "error"])
    client.on(kind, record(kind));
  /** The first event of `kind` from index `from` of events on (all of them by default) that satisfies pred. */
  const next = (kind, pred = () => true, ms = 10000, from = 0) => {
    for (const e of events.slice(from)) if (e.kind === kind && pred(e.value)) return Promise.resolve(e.value);
    return new Promise((resolve, reject) => {
      const w = { kind, pred, resolve };
      w.timer = setTimeout(() => {
        waiters.splice(waiters.indexOf(w), 1);
        reject(new Error(`no ${kind} in ${ms} ms; saw ${[...new Set(events.map((e) => e.kind))].join(", ")}`));
      }, ms);
      // A wait that loses a race (a service's response against its failure) must not hold node.
      w.timer.unref();
      waiters.push(w);
    });
  };
  return { ws, client, events, next };
}

/** The HTTP status a refused upgrade answers. */
function refusedStatus(url, options = {}, protocols = [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url, protocols, options);
    ws.on("unexpected-response", (req, res) => {
      resolve(res.statusCode);
      // Our side hangs up: the server half-closes after a refusal and would hold the socket
      // (and so node) until its write timeout.
      res.destroy();
      req.destroy();
    });
    ws.on("open", () => {
      ws.close();
      reject(new Error(`${url} was accepted`));
    });
    ws.on("error", () => {});
  });
}

let callId = 1;
/** Calls a service by name; resolves with the decoded JSON response or rejects with the failure. */
async function callService(conn, services, name, request) {
  const svc = services.find((s) => s.name === name);
  assert.ok(svc, `service ${name} advertised`);
  const id = callId++;
  const from = conn.events.length;
  conn.client.sendServiceCallRequest({
    serviceId: svc.id, callId: id, encoding: "json", data: new TextEncoder().encode(JSON.stringify(request)),
  });
  const answer = await Promise.race([
    conn.next("serviceCallResponse", (r) => r.callId === id, 30000, from).then((r) => ({ ok: r })),
    conn.next("serviceCallFailure", (f) => f.callId === id, 30000, from).then((f) => ({ fail: f })),
  ]);
  if (answer.fail) throw new Error(answer.fail.message);
  assert.equal(answer.ok.serviceId, svc.id);
  assert.equal(answer.ok.encoding, "json");
  return JSON.parse(decoder.decode(answer.ok.data));
}

test("serverInfo, channels, 2 s of state, parameters and services with FoxgloveClient", async () => {
  const { port } = await startServer();
  const conn = connect(`ws://127.0.0.1:${port}/foxglove`);
  const info = await conn.next("serverInfo");
  assert.match(info.name, /^auvtune /);
  for (const cap of ["time", "parameters", "parametersSubscribe", "services"]) assert.ok(info.capabilities.includes(cap), cap);
  assert.deepEqual(info.supportedEncodings, ["json"]);
  assert.equal(typeof info.sessionId, "string");
  assert.ok(info.sessionId.length > 8);

  const channels = await conn.next("advertise");
  assert.deepEqual(channels.map((c) => c.topic).sort(), Object.keys(TOPICS).sort());
  for (const c of channels) {
    assert.equal(c.encoding, "json", c.topic);
    assert.equal(c.schemaEncoding, "jsonschema", c.topic);
    assert.equal(c.schemaName, TOPICS[c.topic], c.topic);
    const schema = JSON.parse(c.schema);
    assert.equal(schema.type, "object", c.topic);
  }
  const services = await conn.next("advertiseServices");
  assert.deepEqual(services.map((s) => s.name).sort(), ["pause", "reset", "set_controller", "snapshot", "step", "resume"].sort());
  for (const s of services) {
    assert.equal(s.request.encoding, "json");
    assert.equal(s.request.schemaEncoding, "jsonschema");
    assert.equal(JSON.parse(s.request.schema).type, "object");
    assert.equal(JSON.parse(s.response.schema).type, "object");
  }
  const byTopic = Object.fromEntries(channels.map((c) => [c.topic, c.id]));

  // -- Data: subscribe /auv/state, /tf and /scene; decode until 2 s of simulated time passed.
  const subState = conn.client.subscribe(byTopic["/auv/state"]);
  const subTf = conn.client.subscribe(byTopic["/tf"]);
  const subScene = conn.client.subscribe(byTopic["/scene"]);
  const scene = await conn.next("message", (m) => m.subscriptionId === subScene);
  const sceneMsg = JSON.parse(decoder.decode(scene.data));
  assert.deepEqual(sceneMsg.entities.map((e) => e.id), ["tank", "vehicle"]);
  const first = await conn.next("message", (m) => m.subscriptionId === subState);
  await conn.next("message", (m) => m.subscriptionId === subState && m.timestamp >= first.timestamp + 2_100_000_000n, 20000);
  const states = conn.events.filter((e) => e.kind === "message" && e.value.subscriptionId === subState).map((e) => e.value);
  let prev = null;
  const gaps = [];
  for (const m of states) {
    const s = JSON.parse(decoder.decode(m.data));
    // The frame's timestamp is the simulated time of the message, in ns.
    assert.equal(m.timestamp, BigInt(Math.round(s.t * 1e9)));
    assert.ok(s.attitude.quaternion && s.attitude.euler_deg && s.rates_radps && s.position_m && s.torque_Nm);
    if (prev !== null) {
      assert.ok(m.timestamp > prev, "timestamps advance");
      gaps.push(Number(m.timestamp - prev) / 1e6);
    }
    prev = m.timestamp;
  }
  assert.ok(states.length >= 200, `at least 2 s at 100 Hz (got ${states.length})`);
  // 100 Hz of simulated time by default: 10 ms between messages (a stalled batch drops none here).
  gaps.sort((a, b) => a - b);
  assert.equal(gaps[Math.floor(gaps.length / 2)], 10);
  const times = conn.events.filter((e) => e.kind === "time").map((e) => e.value.timestamp);
  assert.ok(times.length > 20, "time frames arrive");
  for (let i = 1; i < times.length; i++) assert.ok(times[i] >= times[i - 1], "time never goes back");
  assert.ok(times[times.length - 1] >= first.timestamp + 2_000_000_000n);
  const tf = conn.events.filter((e) => e.kind === "message" && e.value.subscriptionId === subTf)
    .slice(0, 2).map((e) => JSON.parse(decoder.decode(e.value.data)));
  assert.deepEqual(tf.map((t) => `${t.parent_frame_id}>${t.child_frame_id}`), ["ned>base_link", "ned>base_link_desired"]);
  conn.client.unsubscribe(subTf);
  conn.client.unsubscribe(subScene);

  // -- Parameters: read them all, compare with GET /api/config.
  conn.client.getParameters([], "all");
  const all = await conn.next("parameterValues", (p) => p.id === "all");
  const cfg0 = (await rest(port, "GET", "/api/config")).body;
  const param = (list, name) => list.parameters.find((p) => p.name === name);
  assert.deepEqual(param(all, "controllers.pid.kp").value, cfg0.controllers.pid.kp);
  assert.equal(param(all, "controllers.pid.kp").type, "float64_array");
  assert.equal(param(all, "controllers.active").value, cfg0.controller);
  assert.deepEqual(param(all, "controllers.adaptive.gamma").value, cfg0.controllers.adaptive.gamma);
  assert.equal(param(all, "setpoint.theta_deg").type, "float64");

  // Set a gain: answered with the new value, and GET /api/config has it.
  conn.client.subscribeParameterUpdates(["controllers.pid.kp"]);
  conn.client.setParameters([{ name: "controllers.pid.kp", value: [70, 70, 50], type: "float64_array" }], "set-kp");
  const setAnswer = await conn.next("parameterValues", (p) => p.id === "set-kp");
  assert.deepEqual(param(setAnswer, "controllers.pid.kp").value, [70, 70, 50]);
  assert.deepEqual((await rest(port, "GET", "/api/config")).body.controllers.pid.kp, [70, 70, 50]);

  // A change by another route (REST) is pushed to the subscriber.
  const fromRest = conn.events.length;
  assert.equal((await rest(port, "PUT", "/api/gains/pid", { kp: [80, 80, 60] })).status, 200);
  const pushed = await conn.next("parameterValues", (p) => p.id === undefined && param(p, "controllers.pid.kp"), 10000, fromRest);
  assert.deepEqual(param(pushed, "controllers.pid.kp").value, [80, 80, 60]);

  // Subscribed to every parameter (an empty list): a setpoint put by REST comes as setpoint.*.
  conn.client.subscribeParameterUpdates([]);
  const fromSetpoint = conn.events.length;
  assert.equal((await rest(port, "PUT", "/api/setpoint", { theta_deg: 15 })).status, 200);
  const pushedSp = await conn.next("parameterValues", (p) => p.id === undefined && param(p, "setpoint.theta_deg"), 10000, fromSetpoint);
  assert.equal(param(pushedSp, "setpoint.theta_deg").value, 15);
  conn.client.unsubscribeParameterUpdates([]);
  conn.client.subscribeParameterUpdates(["controllers.pid.kp"]);

  // A refused value: a status naming it, the current value in the answer, nothing changed;
  // with a good value beside it, that one is not applied either.
  const before = (await rest(port, "GET", "/api/config")).body.controllers;
  const fromBad = conn.events.length;
  conn.client.setParameters([
    { name: "controllers.pid.kd", value: [1, 2, 3], type: "float64_array" },
    { name: "controllers.pid.kp", value: [-1, 70, 50], type: "float64_array" },
  ], "set-bad");
  const badAnswer = await conn.next("parameterValues", (p) => p.id === "set-bad", 10000, fromBad);
  assert.deepEqual(param(badAnswer, "controllers.pid.kp").value, [80, 80, 60]);
  assert.deepEqual(param(badAnswer, "controllers.pid.kd").value, before.pid.kd);
  const refusal = await conn.next("status", (s) => s.level === 2, 10000, fromBad);
  assert.match(refusal.message, /controllers\.pid\.kp/);
  assert.match(refusal.message, /valid/);
  assert.deepEqual((await rest(port, "GET", "/api/config")).body.controllers, before);
  const fromUnknown = conn.events.length;
  conn.client.setParameters([{ name: "controllers.pid.nope", value: 1 }], "set-unknown");
  await conn.next("parameterValues", (p) => p.id === "set-unknown", 10000, fromUnknown);
  assert.match((await conn.next("status", (s) => s.level === 2, 10000, fromUnknown)).message, /controllers\.pid\.nope/);
  assert.deepEqual((await rest(port, "GET", "/api/config")).body.controllers, before);

  // -- Services: pause, then step 50 control steps (50 ms): the time moves by exactly that.
  const paused = await callService(conn, services, "pause", {});
  assert.equal(paused.ok, true);
  assert.equal((await rest(port, "GET", "/api/state")).body.status.running, false);
  const stepped = await callService(conn, services, "step", { steps: 50 });
  assert.equal(stepped.steps, 50);
  assert.ok(Math.abs(stepped.t - paused.t - 0.05) < 1e-9, `step moved ${stepped.t - paused.t} s`);
  // The clients' clock is the latest sample's time: the control instant of the last step, one
  // control period (1 ms at controllers.rate_hz 1000) before the time the ack reports.
  await conn.next("time", (t) => t.timestamp === BigInt(Math.round((stepped.t - 0.001) * 1e9)));
  await assert.rejects(callService(conn, services, "step", { steps: 0 }), /steps/);
  await assert.rejects(callService(conn, services, "set_controller", { controller: "lqr" }), /controller/);
  assert.equal((await callService(conn, services, "set_controller", { controller: "adaptive" })).ok, true);
  assert.equal((await rest(port, "GET", "/api/config")).body.controller, "adaptive");

  // Snapshot: a PNG of the live scene.
  const snap = await callService(conn, services, "snapshot", { size: "64x48" });
  assert.equal(snap.media_type, "image/png");
  const png = Buffer.from(snap.png_base64, "base64");
  assert.equal(png.length, snap.bytes);
  assert.deepEqual([...png.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  const onDisk = await callService(conn, services, "snapshot", { size: "32x24", camera: "top", output: "path" });
  assert.equal(onDisk.png_base64, undefined);
  const file = readFileSync(onDisk.path);
  assert.equal(file.length, onDisk.bytes);
  assert.deepEqual([...file.subarray(0, 4)], [0x89, 0x50, 0x4e, 0x47]);
  await assert.rejects(callService(conn, services, "snapshot", { camera: "fisheye" }), /camera/);

  // Reset: a new session id, in the answer and in a new serverInfo.
  const fromReset = conn.events.length;
  const reset = await callService(conn, services, "reset", {});
  assert.notEqual(reset.sessionId, info.sessionId);
  const info2 = await conn.next("serverInfo", () => true, 10000, fromReset);
  assert.equal(info2.sessionId, reset.sessionId);
  conn.client.close();
});

test("guards: Origin, subprotocol, token off loopback (also in the URL query)", async () => {
  const { port } = await startServer(["--allow-origin", "https://app.foxglove.dev"]);
  const url = `ws://127.0.0.1:${port}/foxglove`;
  assert.equal(await refusedStatus(url, { origin: "https://evil.example" }), 403);
  assert.equal(await refusedStatus(url, {}, ["some.other.v1"]), 400);
  const allowed = connect(url, { origin: "https://app.foxglove.dev" });
  await allowed.next("serverInfo");
  allowed.client.close();

  // Bound to every address: the token is required, and Foxglove clients pass it in the query.
  const { port: open, token } = await startServer(["--host", "0.0.0.0"]);
  assert.ok(token, "a token off loopback");
  const openUrl = `ws://127.0.0.1:${open}/foxglove`;
  assert.equal(await refusedStatus(openUrl), 401);
  assert.equal(await refusedStatus(`${openUrl}?token=${"0".repeat(token.length)}`), 401);
  const authed = connect(`${openUrl}?token=${token}`);
  const info = await authed.next("serverInfo");
  assert.ok(info.capabilities.includes("parameters"));
  authed.client.close();
});
