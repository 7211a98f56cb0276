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
// A large bag for streaming measurements (not run in CI): SPEC {"compression", "synthetic":
// {"megabytes": N, "width": W, "height": H}} writes 30 Hz rgb8 colour + 16UC1 depth frames and
// 100 Hz joint states until the payload reaches N MB.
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
  if (value instanceof Uint8Array) return value;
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

if (spec.synthetic) spec.messages = syntheticMessages(spec.synthetic);

function* syntheticMessages({ megabytes, width = 640, height = 480 }) {
  const t0 = 1700000000n * 1000000000n;
  const rgb = new Uint8Array(width * height * 3);
  const depth = new Uint8Array(width * height * 2);
  let bytes = 0;
  const names = [1, 2, 3, 4, 5, 6, 7].map((j) => `fr3_joint${j}`);
  for (let k = 0; bytes < megabytes * 1024 * 1024; ++k) {
    const t = t0 + BigInt(k) * 33333333n;
    const stamp = { sec: Number(t / 1000000000n), nanosec: Number(t % 1000000000n) };
    for (let i = 0; i < rgb.length; i += 97) rgb[i] = (i + k) & 255;  // frames differ, compress like video
    for (let i = 0; i < depth.length; i += 89) depth[i] = (i * 7 + k) & 255;
    const header = { stamp, frame_id: "camera_color_optical_frame" };
    yield { topic: "/camera/color/image_raw", type: "sensor_msgs/msg/Image", log_time_ns: t.toString(),
            msg: { header, height, width, encoding: "rgb8", is_bigendian: 0, step: width * 3, data: rgb } };
    yield { topic: "/camera/aligned_depth_to_color/camera_info", type: "sensor_msgs/msg/CameraInfo", log_time_ns: t.toString(),
            msg: { header, height, width, distortion_model: "plumb_bob", d: [0, 0, 0, 0, 0],
                   k: [615, 0, width / 2, 0, 615, height / 2, 0, 0, 1], r: [1, 0, 0, 0, 1, 0, 0, 0, 1],
                   p: [615, 0, width / 2, 0, 0, 615, height / 2, 0, 0, 0, 1, 0], binning_x: 0, binning_y: 0,
                   roi: { x_offset: 0, y_offset: 0, height: 0, width: 0, do_rectify: false } } };
    yield { topic: "/camera/aligned_depth_to_color/image_raw", type: "sensor_msgs/msg/Image", log_time_ns: (t + 1n).toString(),
            msg: { header, height, width, encoding: "16UC1", is_bigendian: 0, step: width * 2, data: depth } };
    for (let j = 0; j < 3; ++j) {
      const tj = t + BigInt(j) * 10000000n + 2n;
      yield { topic: "/joint_states", type: "sensor_msgs/msg/JointState", log_time_ns: tj.toString(),
              msg: { header: { stamp: { sec: Number(tj / 1000000000n), nanosec: Number(tj % 1000000000n) }, frame_id: "" },
                     name: names, position: names.map((_, i) => 0.1 * i + 1e-4 * k), velocity: [], effort: [] } };
    }
    bytes += rgb.length + depth.length;
  }
}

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
console.error(`write_bag: ${compression} chunks -> ${outPath}`);
