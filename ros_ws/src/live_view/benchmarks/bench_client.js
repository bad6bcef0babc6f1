// Benchmark client for bench_bridge.py: subscribes to the given topics (or every channel with
// "*") on a Foxglove WebSocket server and writes one line per message to stdout:
//   topic <TAB> receive wall time [ms] <TAB> header stamp [ms] (bytes 4..12 of the CDR) <TAB> md5 of the content
// Usage: node bench_client.js CLIENT_NODE_MODULES URL TOPIC... ; stops on stdin close.
"use strict";
const path = require("path");
const modules = process.argv[2];
const { FoxgloveClient } = require(path.join(modules, "@foxglove/ws-protocol"));
const WebSocket = require(path.join(modules, "ws"));
const crypto = require("crypto");
const { performance } = require("perf_hooks");

const url = process.argv[3];
const wanted = new Set(process.argv.slice(4));
const client = new FoxgloveClient({ ws: new WebSocket(url, ["foxglove.sdk.v1"]) });
const topics = new Map();
const subscribed = new Set();
const out = [];
client.on("advertise", (channels) => {
  for (const ch of channels) {
    if ((wanted.has("*") || wanted.has(ch.topic)) && !subscribed.has(ch.topic)) {
      subscribed.add(ch.topic);
      topics.set(client.subscribe(ch.id), ch.topic);
      process.stderr.write(`subscribed ${ch.topic}\n`);
    }
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const now = performance.timeOrigin + performance.now();
  const buf = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
  const stamp = buf.length >= 12 ? buf.readInt32LE(4) * 1e3 + buf.readUInt32LE(8) / 1e6 : 0;
  // the content after the encapsulation header, without trailing zero bytes: the alignment
  // padding is present in the copy sent to other processes and absent in a same-process one
  let end = buf.length;
  while (end > 4 && buf[end - 1] === 0) end--;
  const hash = crypto.createHash("md5").update(buf.subarray(4, end)).digest("hex");
  out.push(`${topics.get(subscriptionId)}\t${now.toFixed(3)}\t${stamp.toFixed(3)}\t${hash}\n`);
  if (out.length >= 256) process.stdout.write(out.splice(0).join(""));
});
client.on("error", (e) => process.stderr.write(`error ${e && e.message}\n`));
process.stdin.on("data", () => {});
// stdout to a pipe is asynchronous: exit only once the last lines are written
process.stdin.on("end", () => {
  client.close();
  process.stdout.write(out.splice(0).join(""), () => process.exit(0));
});
