// An independent Foxglove WebSocket client (npm @foxglove/ws-protocol + ws) driven over stdio.
// Usage: node client.js ws://127.0.0.1:PORT
// Reads one JSON command per line on stdin and writes one JSON event per line on stdout:
//   {"cmd":"subscribe","topic":T}                 -> {"event":"subscribed","topic":T,"subscriptionId":N}
//   {"cmd":"advertise","topic":T,"encoding":E,"schemaName":S}  -> {"event":"advertised","topic":T,"channelId":N}
//   {"cmd":"send","channelId":N,"json":OBJ} or {"cmd":"send","channelId":N,"base64":B}
//   {"cmd":"getParameters","names":[...],"id":I} / {"cmd":"setParameters","parameters":[...],"id":I}
//   {"cmd":"fetchAsset","uri":U,"requestId":N}
//   {"cmd":"callService","service":NAME,"callId":N,"json":OBJ}
//   {"cmd":"close"}
// Server events are forwarded: serverInfo, advertise (channels with their schemas), message
// (payload base64), time, parameterValues, fetchAssetResponse (data base64),
// advertiseServices, serviceCallResponse (data as text), serviceCallFailure, status,
// connectionGraphUpdate.
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const readline = require("readline");

const url = process.argv[2];
// SDK servers accept only foxglove.sdk.v1 (this client cannot read the v1.1 schema table).
const client = new FoxgloveClient({ ws: new WebSocket(url, ["foxglove.sdk.v1"]) });
const channels = new Map(); // topic -> channel
const services = new Map(); // name -> service
const subscriptions = new Map(); // subscriptionId -> topic
const pendingSubscribe = new Set();

function emit(obj) {
  process.stdout.write(
    JSON.stringify(obj, (_k, v) => (typeof v === "bigint" ? v.toString() : v)) + "\n",
  );
}
function b64(view) {
  return Buffer.from(view.buffer, view.byteOffset, view.byteLength).toString("base64");
}
function trySubscribe(topic) {
  const channel = channels.get(topic);
  if (!channel) return false;
  const id = client.subscribe(channel.id);
  subscriptions.set(id, topic);
  emit({ event: "subscribed", topic, subscriptionId: id });
  return true;
}

client.on("open", () => emit({ event: "open" }));
client.on("error", (err) => emit({ event: "error", message: String(err && err.message ? err.message : err) }));
client.on("close", () => { emit({ event: "close" }); process.exit(0); });
client.on("serverInfo", (info) => emit({ event: "serverInfo", info }));
client.on("status", (status) => emit({ event: "status", status }));
client.on("advertise", (list) => {
  for (const ch of list) channels.set(ch.topic, ch);
  emit({ event: "advertise", channels: list });
  for (const topic of [...pendingSubscribe]) if (trySubscribe(topic)) pendingSubscribe.delete(topic);
});
client.on("unadvertise", (ids) => emit({ event: "unadvertise", channelIds: ids }));
client.on("message", ({ subscriptionId, timestamp, data }) =>
  emit({ event: "message", topic: subscriptions.get(subscriptionId), timestamp, base64: b64(data) }));
client.on("time", ({ timestamp }) => emit({ event: "time", timestamp }));
client.on("parameterValues", (values) => emit({ event: "parameterValues", ...values }));
client.on("fetchAssetResponse", (r) =>
  emit({ event: "fetchAssetResponse", requestId: r.requestId, status: r.status,
         error: r.status === 0 ? undefined : r.error,
         base64: r.status === 0 ? b64(r.data) : undefined }));
client.on("advertiseServices", (list) => {
  for (const s of list) services.set(s.name, s);
  emit({ event: "advertiseServices", services: list.map((s) => ({ id: s.id, name: s.name, type: s.type })) });
});
client.on("serviceCallResponse", (r) =>
  emit({ event: "serviceCallResponse", callId: r.callId, encoding: r.encoding,
         text: Buffer.from(r.data.buffer, r.data.byteOffset, r.data.byteLength).toString("utf8") }));
client.on("serviceCallFailure", (r) => emit({ event: "serviceCallFailure", ...r }));
client.on("connectionGraphUpdate", (g) => emit({ event: "connectionGraphUpdate", graph: g }));

const rl = readline.createInterface({ input: process.stdin });
rl.on("line", (line) => {
  if (!line.trim()) return;
  let cmd;
  try { cmd = JSON.parse(line); } catch (e) { emit({ event: "badCommand", line }); return; }
  switch (cmd.cmd) {
    case "subscribe":
      if (!trySubscribe(cmd.topic)) pendingSubscribe.add(cmd.topic);
      break;
    case "advertise": {
      const id = client.advertise({ topic: cmd.topic, encoding: cmd.encoding, schemaName: cmd.schemaName,
                                    schema: cmd.schema, schemaEncoding: cmd.schemaEncoding });
      emit({ event: "advertised", topic: cmd.topic, channelId: id });
      break;
    }
    case "send": {
      const bytes = cmd.base64 !== undefined ? Buffer.from(cmd.base64, "base64")
                                             : Buffer.from(JSON.stringify(cmd.json), "utf8");
      client.sendMessage(cmd.channelId, new Uint8Array(bytes));
      break;
    }
    case "getParameters": client.getParameters(cmd.names, cmd.id); break;
    case "setParameters": client.setParameters(cmd.parameters, cmd.id); break;
    case "subscribeConnectionGraph": client.subscribeConnectionGraph(); break;
    case "fetchAsset": client.fetchAsset(cmd.uri, cmd.requestId); break;
    case "callService": {
      const service = services.get(cmd.service);
      if (!service) { emit({ event: "noService", service: cmd.service }); break; }
      const body = Buffer.from(JSON.stringify(cmd.json), "utf8");
      client.sendServiceCallRequest({ serviceId: service.id, callId: cmd.callId, encoding: "json",
                                      data: new DataView(body.buffer, body.byteOffset, body.byteLength) });
      break;
    }
    case "close": client.close(); break;
    default: emit({ event: "badCommand", line });
  }
});
rl.on("close", () => client.close());
