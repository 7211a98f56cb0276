// Test-time writer of ROS 2 MCAP bags through independent, real implementations: Foxglove's
// @mcap/core (MCAP container, chunking, CRCs), @foxglove/rosmsg2-serialization (ROS 2 CDR) with
// the Humble definitions of @foxglove/rosmsg-msgs-common, zstd via @foxglove/wasm-zstd and lz4
// frames via lz4js. Versions pinned in tests/package.json.
//
//   node tests/bag/write_bag.mjs SPEC.json OUT.mcap
//
// SPEC: {"compression": "zstd" | "lz4" | "none", "chunk_size": bytes,
//        "messages": [{"topic", "type": "pkg/msg/Type", "log_time_ns": "decimal string", "msg": {...}}]}
// In "msg", {"$base64": "..."} stands for a uint8[] and times are {"sec", "nanosec"}.
import { readFileSync, openSync, writeSync, closeSync, renameSync } from "node:fs";
import { McapWriter } from "@mcap/core";
import { MessageWriter } from "@foxglove/rosmsg2-serialization";
import { ros2humble } from "@foxglove/rosmsg-msgs-common";
import { stringify } from "@foxglove/rosmsg";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "lz4js";

const [specPath, outPath] = process.argv.slice(2);
if (!specPath || !outPath) {
  console.error("usage: node write_bag.mjs SPEC.json OUT.mcap");
  process.exit(2);
}
const spec = JSON.parse(readFileSync(specPath, "utf8"));

// "sensor_msgs/msg/Image" -> the root definition and every nested one it needs.
function definitionsOf(type) {
  const short = type.replace("/msg/", "/");
  const out = [];
  const seen = new Set();
  const visit = (name) => {
    if (seen.has(name)) return;
    seen.add(name);
    const def = ros2humble[name];
    if (!def) throw new Error(`no Humble definition of ${name}`);
    out.push(def);
    for (const f of def.definitions) if (f.isComplex) visit(f.type);
  };
  visit(short);
  return out;
}

function revive(value) {
  if (Array.isArray(value)) return value.map(revive);
  if (value && typeof value === "object") {
    if (typeof value.$base64 === "string") return new Uint8Array(Buffer.from(value.$base64, "base64"));
    const o = {};
    for (const [k, v] of Object.entries(value)) o[k] = revive(v);
    return o;
  }
  return value;
}

class FileWritable {
  constructor(path) {
    this.fd = openSync(path, "w");
    this.pos = 0n;
  }
  async write(buffer) {
    writeSync(this.fd, buffer);
    this.pos += BigInt(buffer.byteLength);
  }
  position() {
    return this.pos;
  }
}

await zstd.isLoaded;
const compressors = {
  none: undefined,
  zstd: (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 3) }),
  lz4: (data) => ({ compression: "lz4", compressedData: new Uint8Array(lz4.compress(data)) }),
};
const compression = spec.compression ?? "zstd";
if (!(compression in compressors)) throw new Error(`unknown compression ${compression}`);

const tmpPath = `${outPath}.tmp`;
const writable = new FileWritable(tmpPath);
const writer = new McapWriter({
  writable,
  useChunks: true,
  chunkSize: spec.chunk_size ?? 1024 * 1024,
  compressChunk: compressors[compression],
});
await writer.start({ profile: "ros2", library: "tasc tests/bag/write_bag.mjs" });

const channels = new Map();
const encoders = new Map();
const sequence = new Map();
for (const m of spec.messages) {
  if (!channels.has(m.topic)) {
    const defs = definitionsOf(m.type);
    const schemaId = await writer.registerSchema({
      name: m.type,
      encoding: "ros2msg",
      data: new TextEncoder().encode(stringify(defs)),
    });
    const channelId = await writer.registerChannel({
      topic: m.topic,
      schemaId,
      messageEncoding: "cdr",
      metadata: new Map(),
    });
    channels.set(m.topic, channelId);
    encoders.set(m.topic, new MessageWriter(defs));
    sequence.set(m.topic, 0);
  }
  const data = encoders.get(m.topic).writeMessage(revive(m.msg));
  const t = BigInt(m.log_time_ns);
  const seq = sequence.get(m.topic);
  sequence.set(m.topic, seq + 1);
  await writer.addMessage({ channelId: channels.get(m.topic), sequence: seq, logTime: t, publishTime: t, data });
}
await writer.end();
closeSync(writable.fd);
renameSync(tmpPath, outPath);
console.error(`write_bag: ${spec.messages.length} messages, ${compression} chunks -> ${outPath}`);
