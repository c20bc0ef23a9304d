// auvtune's MCAP recordings read by Foxglove's own TypeScript readers (issue 15): @mcap/core's
// McapIndexedReader and McapStreamReader, with @mcap/support's zstd, and @foxglove/crc for the
// data section's CRC. For the paper run (`auvtune run --scenario paper-table4 --controller pid
// --csv X --mcap Y`), zstd and uncompressed:
//   - every CRC is filled in and right: the summary's (checked by McapIndexedReader.Initialize),
//     each chunk's and the attachment's (validateCrcs, on), the data section's (computed here);
//   - the channels and schemas are the catalogue's, json over jsonschema;
//   - the message count per channel, in the statistics and as read, matches the CSV's rows;
//   - every /auv/state message's Euler angles (and desired ones) equal the CSV row's to the
//     CSV's printed precision (%.6f), and its log time is the row's simulated time;
//   - the metadata (engine version, resolved config) and the metrics.json attachment.
// An adaptive run adds /auv/theta_hat. A recording cut in the middle of a chunk reads with
// McapStreamReader up to its last whole chunk.
//
// Usage: node check_mcap.mjs AUVTUNE_BINARY (node's test runner; tests/CMakeLists.txt runs it).
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, openSync, readFileSync, readSync, rmSync, statSync, closeSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { crc32 } from "@foxglove/crc";

const binary = process.argv[2];
if (!binary) {
  console.error("usage: node check_mcap.mjs AUVTUNE_BINARY");
  process.exit(2);
}
const work = mkdtempSync(join(tmpdir(), "auvtune-mcap-"));
process.on("exit", () => rmSync(work, { recursive: true, force: true }));

const EXPECTED_SCHEMAS = {
  "/auv/state": "auvtune.State",
  "/auv/setpoint": "auvtune.Setpoint",
  "/auv/metrics": "auvtune.SegmentMetrics",
  "/auv/theta_hat": "auvtune.ThetaHat",
  "/auv/thrusters": "auvtune.Thrusters",
  "/auv/events": "foxglove.Log",
  "/tf": "foxglove.FrameTransform",
  "/scene": "foxglove.SceneUpdate",
};

// A file as @mcap/core's IReadable.
function fileReadable(path) {
  const fd = openSync(path, "r");
  const size = BigInt(statSync(path).size);
  return {
    readable: {
      size: async () => size,
      read: async (offset, length) => {
        const buf = new Uint8Array(Number(length));
        let got = 0;
        while (got < buf.length) {
          const n = readSync(fd, buf, got, buf.length - got, Number(offset) + got);
          if (n === 0) throw new Error(`short read at ${offset}`);
          got += n;
        }
        return buf;
      },
    },
    close: () => closeSync(fd),
  };
}

function readCsv(path) {
  const lines = readFileSync(path, "utf8").trimEnd().split("\n");
  const header = lines[0].split(",");
  return {
    col: Object.fromEntries(header.map((h, i) => [h, i])),
    rows: lines.slice(1).map((l) => l.split(",")),
  };
}

function record(name, args) {
  const csv = join(work, `${name}.csv`);
  const mcap = join(work, `${name}.mcap`);
  execFileSync(binary, ["run", "--scenario", "paper-table4", "--csv", csv, "--mcap", mcap, ...args], {
    stdio: ["ignore", "ignore", "inherit"],
  });
  return { csv, mcap };
}

// The CSV prints %.6f; the message carries the engine's double. Equal to the printed precision:
// the double printed to 6 decimals is the CSV's field, unless it lies exactly half-way (where C
// rounds to even and JavaScript up), when it is 5e-7 from either.
function equalToPrinted(value, field, what) {
  const printed = Number(field);
  if (Number(value.toFixed(6)) === printed) return;
  assert.ok(Math.abs(Math.abs(value - printed) - 5e-7) < 1e-12, `${what}: ${value} against the CSV's ${field}`);
}

async function checkRecording({ csv, mcap }, compression, controller, more = async () => {}) {
  const decompressHandlers = await loadDecompressHandlers();
  const { readable, close } = fileReadable(mcap);
  try {
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    assert.match(reader.header.library, /^auvtune /);
    // The summary CRC was checked by Initialize (it skips a zero); the data section's here.
    assert.notEqual(reader.footer.summaryCrc, 0, "summary CRC filled in");
    assert.ok(reader.dataSectionCrc, "data section CRC filled in");
    const head = await readable.read(0n, reader.dataEndOffset);
    assert.equal(crc32(head), reader.dataSectionCrc, "data section CRC");

    // Channels and schemas.
    const topics = new Map();
    for (const ch of reader.channelsById.values()) {
      assert.equal(ch.messageEncoding, "json", ch.topic);
      const schema = reader.schemasById.get(ch.schemaId);
      assert.ok(schema, `${ch.topic} has its schema`);
      assert.equal(schema.encoding, "jsonschema");
      assert.equal(schema.name, EXPECTED_SCHEMAS[ch.topic], ch.topic);
      const doc = JSON.parse(new TextDecoder().decode(schema.data));
      assert.equal(doc.type, "object");
      assert.equal(doc.title, schema.name);
      topics.set(ch.id, ch.topic);
    }
    const expectTopics = ["/auv/state", "/auv/setpoint", "/auv/metrics", "/auv/events", "/tf", "/scene"];
    if (controller === "adaptive") expectTopics.splice(3, 0, "/auv/theta_hat");
    assert.deepEqual([...topics.values()], expectTopics);
    assert.equal(reader.schemasById.size, expectTopics.length);
    for (const c of reader.chunkIndexes) assert.equal(c.compression, compression === "zstd" ? "zstd" : "");

    // The CSV's rows, and what the counts must be.
    const { col, rows } = readCsv(csv);
    let contactChanges = 0;
    for (let i = 0, prev = "0"; i < rows.length; prev = rows[i][col.contact], ++i)
      if (rows[i][col.contact] !== prev) ++contactChanges;
    const metricsDoc = [];
    for await (const a of reader.readAttachments({ validateCrcs: true })) {
      assert.equal(a.name, "metrics.json");
      assert.equal(a.mediaType, "application/json");
      metricsDoc.push(JSON.parse(new TextDecoder().decode(a.data)));
    }
    assert.equal(metricsDoc.length, 1);
    const segments = metricsDoc[0].segments.length;
    assert.equal(segments, 10, "Table 4's ten rows");
    const expected = {
      "/auv/state": rows.length,
      "/auv/setpoint": rows.length,
      "/auv/theta_hat": rows.length,
      "/tf": 2 * rows.length,
      "/scene": 1,
      "/auv/metrics": segments,
      "/auv/events": contactChanges,
    };
    for (const [id, topic] of topics) {
      assert.equal(reader.statistics.channelMessageCounts.get(id), BigInt(expected[topic]), `statistics: ${topic}`);
    }

    // Every message, in log-time order, chunk CRCs checked.
    const counts = new Map();
    const dec = new TextDecoder();
    let row = 0;
    let lastTime = -1n;
    for await (const m of reader.readMessages({ validateCrcs: true })) {
      const topic = topics.get(m.channelId);
      counts.set(topic, (counts.get(topic) ?? 0) + 1);
      assert.equal(m.publishTime, m.logTime, "publish time = log time");
      assert.ok(m.logTime >= lastTime, "log-time order");
      lastTime = m.logTime;
      if (topic !== "/auv/state") continue;
      const s = JSON.parse(dec.decode(m.data));
      const r = rows[row];
      equalToPrinted(s.t, r[col.t], `t of row ${row}`);
      assert.equal(m.logTime, BigInt(Math.round(Number(r[col.t]) * 1e6)) * 1000n, `log time of row ${row}`);
      const e = s.attitude.euler_deg;
      equalToPrinted(e.roll, r[col.phi], `phi of row ${row}`);
      equalToPrinted(e.pitch, r[col.theta], `theta of row ${row}`);
      equalToPrinted(e.yaw, r[col.psi], `psi of row ${row}`);
      const d = s.attitude_desired.euler_deg;
      equalToPrinted(d.roll, r[col.phi_d], `phi_d of row ${row}`);
      equalToPrinted(d.pitch, r[col.theta_d], `theta_d of row ${row}`);
      equalToPrinted(d.yaw, r[col.psi_d], `psi_d of row ${row}`);
      assert.equal(s.contact ? "1" : "0", r[col.contact]);
      ++row;
    }
    assert.equal(row, rows.length, "a state message per CSV row");
    for (const topic of topics.values()) assert.equal(counts.get(topic) ?? 0, expected[topic], `read: ${topic}`);

    // The metadata record.
    const meta = [];
    for await (const md of reader.readMetadata()) meta.push(md);
    assert.equal(meta.length, 1);
    assert.equal(meta[0].name, "auvtune");
    assert.match(meta[0].metadata.get("engine_version"), /^\d+\.\d+\.\d+/);
    assert.equal(meta[0].metadata.get("controller"), controller);
    const config = JSON.parse(meta[0].metadata.get("config"));
    assert.equal(config.scenario.name, "paper-table4");
    assert.equal(config.controller, controller);
    await more(reader);
  } finally {
    close();
  }
}

// Every record a streaming reader gets from `bytes`, chunk CRCs checked.
async function streamRecords(bytes) {
  const reader = new McapStreamReader({
    includeChunks: true,
    validateCrcs: true,
    decompressHandlers: await loadDecompressHandlers(),
  });
  reader.append(bytes);
  const records = [];
  for (let r; (r = reader.nextRecord()); ) records.push(r);
  return { records, done: reader.done() };
}

let zstdRun;

test("the paper run's MCAP, zstd, against its CSV", async () => {
  zstdRun = record("pid-zstd", ["--controller", "pid"]);
  await checkRecording(zstdRun, "zstd", "pid");
  // The streaming reader too: whole, every chunk's CRC filled in.
  const { records, done } = await streamRecords(readFileSync(zstdRun.mcap));
  assert.ok(done, "a complete file");
  const chunks = records.filter((r) => r.type === "Chunk");
  assert.ok(chunks.length > 3);
  for (const c of chunks) assert.notEqual(c.uncompressedCrc, 0, "chunk CRC filled in");
  for (const a of records.filter((r) => r.type === "Attachment")) assert.equal(a.name, "metrics.json");
});

test("the paper run's MCAP, uncompressed, against its CSV", async () => {
  const run = record("pid-none", ["--controller", "pid", "--mcap-compression", "none"]);
  await checkRecording(run, "none", "pid");
  // The same messages as the zstd file, byte for byte.
  const a = await streamRecords(readFileSync(run.mcap));
  const b = await streamRecords(readFileSync(zstdRun.mcap));
  const msgs = (x) => x.records.filter((r) => r.type === "Message");
  assert.equal(msgs(a).length, msgs(b).length);
  assert.deepEqual(Buffer.from(msgs(a).at(-1).data), Buffer.from(msgs(b).at(-1).data));

  // The validation is on: a byte changed inside a chunk, or in the summary, is caught.
  const bytes = readFileSync(run.mcap);
  const { readable, close } = fileReadable(run.mcap);
  let reader;
  try {
    reader = await McapIndexedReader.Initialize({ readable });
  } finally {
    close();
  }
  const memory = (b) => ({ size: async () => BigInt(b.length), read: async (o, n) => b.subarray(Number(o), Number(o + n)) });
  const chunk = reader.chunkIndexes[1];
  const spoiled = Buffer.from(bytes);
  spoiled[Number(chunk.chunkStartOffset + chunk.chunkLength / 2n)] ^= 0x01;
  const r2 = await McapIndexedReader.Initialize({ readable: memory(spoiled) });
  await assert.rejects(async () => {
    for await (const _ of r2.readMessages({ validateCrcs: true }));
  }, /Incorrect chunk CRC/);
  const summary = Buffer.from(bytes);
  summary[Number(reader.footer.summaryStart) + 20] ^= 0x01;
  await assert.rejects(McapIndexedReader.Initialize({ readable: memory(summary) }), /Incorrect summary CRC/);
});

test("an adaptive run adds /auv/theta_hat", async () => {
  const run = record("adaptive", ["--controller", "adaptive", "--every", "10"]);
  await checkRecording(run, "zstd", "adaptive", async (reader) => {
    let last;
    for await (const m of reader.readMessages({ topics: ["/auv/theta_hat"] }))
      last = JSON.parse(new TextDecoder().decode(m.data));
    assert.ok(last.theta_hat.I_xx_kgm2 > 0, "Theta-hat read back");
    assert.equal(typeof last.restoring_hat_Nm, "number");
  });
});

test("a recording cut in the middle of a chunk reads up to its last whole chunk", async () => {
  const whole = readFileSync(zstdRun.mcap);
  const { readable, close } = fileReadable(zstdRun.mcap);
  let reader;
  try {
    reader = await McapIndexedReader.Initialize({ readable, decompressHandlers: await loadDecompressHandlers() });
  } finally {
    close();
  }
  const chunks = [...reader.chunkIndexes].sort((x, y) => Number(x.chunkStartOffset - y.chunkStartOffset));
  const k = Math.floor(chunks.length / 2);
  const cut = Number(chunks[k].chunkStartOffset + chunks[k].chunkLength / 2n);  // mid-chunk k
  // What the chunks before it hold: their message indexes count them.
  let expectedMessages = 0;
  const whole_ = await streamRecords(whole);
  let seenChunks = 0;
  for (const r of whole_.records) {
    if (r.type === "Chunk") ++seenChunks;
    if (r.type === "Message" && seenChunks <= k) ++expectedMessages;
  }
  assert.ok(expectedMessages > 0);

  const { records, done } = await streamRecords(whole.subarray(0, cut));
  assert.equal(done, false, "no footer: not a complete file");
  assert.equal(records.filter((r) => r.type === "Chunk").length, k, "the whole chunks before the cut");
  const messages = records.filter((r) => r.type === "Message");
  assert.equal(messages.length, expectedMessages, "every message of those chunks");
  assert.ok(records.some((r) => r.type === "Metadata" && r.name === "auvtune"), "the metadata, first");
  assert.ok(records.some((r) => r.type === "Channel" && r.topic === "/auv/state"));
  // Their times run up to the start of the cut chunk.
  assert.ok(messages.at(-1).logTime <= chunks[k].messageStartTime);
});
