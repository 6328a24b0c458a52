// foxglove_bridge on the launched sim stack, checked with Foxglove's own client and decoders
// (@foxglove/ws-protocol, @foxglove/omgidl-parser, @foxglove/omgidl-serialization):
//   1. every topic of the design is advertised (encoding cdr, schemaEncoding omgidl) with a
//      schema the omgidl parser accepts and that defines its schemaName;
//   2. vehicle/state, subscribed, decodes at 50 Hz (by its own stamps) over 5 s of sim time, and
//      the time capability follows `clock`;
//   3. the controller's target_kmh and mode are set through the parameters capability and seen in
//      controller/status, and the change comes back to a client that subscribed to parameter
//      updates; an out-of-range target comes back as an error status naming it;
//   4. services: controller/e_stop is called through the services capability (request encoded,
//      response decoded with the advertised schemas); controller/rearm is not advertised;
//   5. a client that never reads, subscribed to every channel, does not slow vehicle/state (its
//      rate through a reading client, measured with and without it, compared with generous
//      bounds; the bridge's dropped_frames are reported, not asserted: whether the kernel's socket
//      buffers fill within the run depends on the machine — test_foxglove_bridge asserts the drops).
// Usage: node test_foxglove_bridge.mjs <ddc_launch> <source dir> <udp loopback profile> <domain id>
import { spawn } from "node:child_process";
import assert from "node:assert/strict";
import fs from "node:fs";
import net from "node:net";
import os from "node:os";
import path from "node:path";
import WebSocket from "ws";
import wsProtocol from "@foxglove/ws-protocol";
const { FoxgloveClient } = wsProtocol;
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";

const [launchBinary, sourceDir, loopbackProfile, domainText] = process.argv.slice(2);
const domain = Number(domainText);
const port = 8765 + domain;  // one per stack on a host, as can_port
const canPort = 7000 + domain;
const scratch = fs.mkdtempSync(path.join(os.tmpdir(), "ddc_foxglove_"));

// Topics of the design (docs/architecture.md) that the launched stack has endpoints for.
const kDesignTopics = [
  "vehicle/state", "musashi/joint_command", "musashi/joint_state", "musashi/muscle_command",
  "musashi/muscle_state", "controller/target", "controller/status", "trainer/model", "trainer/progress",
  "recorder/status", "clock", "bond", "diagnostics", "parameter_events", "controller/transition_event",
];
const kTriggerServices = ["controller/e_stop", "plant_sim/reset"];

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function eventually(what, done, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const v = await done();
    if (v) return v;
    if (Date.now() > deadline) throw new Error(`timed out after ${timeoutMs / 1000} s: ${what}`);
    await sleep(50);
  }
}
const stampNs = (s) => BigInt(s.stamp.sec) * 1_000_000_000n + BigInt(s.stamp.nanosec);

// --- the stack ---------------------------------------------------------------------------------
let output = "";
// 10 as in sim.launch.yaml; a sanitizer build sets DDC_REAL_TIME_FACTOR=1.0 (test/node/foxglove/CMakeLists.txt).
const realTimeFactor = process.env.DDC_REAL_TIME_FACTOR ?? "10.0";
const launcher = spawn(launchBinary, [
  path.join(sourceDir, "bringup/sim.launch.yaml"), `real_time_factor:=${realTimeFactor}`, `domain_id:=${domain}`,
  `data_dir:=${path.join(scratch, "data")}`, `can_port:=${canPort}`, `foxglove_port:=${port}`,
], {
  cwd: sourceDir,
  env: { ...process.env, ROS_DOMAIN_ID: String(domain), FASTRTPS_DEFAULT_PROFILES_FILE: loopbackProfile,
         DDC_LOG_DIR: path.join(scratch, "log") },
  stdio: ["ignore", "pipe", "pipe"],
});
launcher.stdout.on("data", (d) => { output += d; });
launcher.stderr.on("data", (d) => { output += d; });
let launcherExited = false;
launcher.on("exit", () => { launcherExited = true; });

async function stopStack() {
  if (launcherExited) return;
  launcher.kill("SIGINT");
  const deadline = Date.now() + 30_000;
  while (!launcherExited && Date.now() < deadline) await sleep(100);
  if (!launcherExited) launcher.kill("SIGKILL");
}

// --- a Foxglove client ---------------------------------------------------------------------------
function connect() {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(`ws://127.0.0.1:${port}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    const client = new FoxgloveClient({ ws });
    const state = { client, ws, info: null, channels: new Map(), services: new Map(), statuses: [],
                    parameterValues: [], times: [], responses: [], failures: [], handlers: new Map() };
    client.on("serverInfo", (i) => { state.info = i; });
    client.on("advertise", (cs) => { for (const c of cs) state.channels.set(c.id, c); });
    client.on("unadvertise", (ids) => { for (const id of ids) state.channels.delete(id); });
    client.on("advertiseServices", (ss) => { for (const s of ss) state.services.set(s.id, s); });
    client.on("status", (s) => state.statuses.push(s));
    client.on("parameterValues", (p) => state.parameterValues.push(p));
    client.on("time", (t) => state.times.push(t.timestamp));
    client.on("serviceCallResponse", (r) => state.responses.push(r));
    client.on("serviceCallFailure", (f) => state.failures.push(f));
    client.on("message", (m) => state.handlers.get(m.subscriptionId)?.(m));
    client.on("open", () => resolve(state));
    client.on("error", (e) => reject(e));
  });
}
const channelOf = (state, topic) => [...state.channels.values()].find((c) => c.topic === topic);
const serviceOf = (state, name) => [...state.services.values()].find((s) => s.name === name);

/// Subscribes to @p topic and decodes every message with its advertised schema.
function subscribeDecoded(state, topic, onMessage) {
  const channel = channelOf(state, topic);
  const reader = new MessageReader(channel.schemaName, parseIDL(channel.schema));
  const id = state.client.subscribe(channel.id);
  state.handlers.set(id, (m) => onMessage(
    reader.readMessage(new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength)), m));
  return id;
}

/// vehicle/state samples over @p wallMs: how many, their sim-time span, and the wall time taken.
async function measureVehicleState(state, wallMs) {
  const stamps = [];
  const id = subscribeDecoded(state, "vehicle/state", (s) => {
    assert.ok(Number.isFinite(s.speed_kmh), "vehicle/state speed_kmh does not decode to a number");
    stamps.push(stampNs(s));
  });
  const start = Date.now();
  await sleep(wallMs);
  state.client.unsubscribe(id);
  const wall_s = (Date.now() - start) / 1000;
  const span_s = stamps.length > 1 ? Number(stamps[stamps.length - 1] - stamps[0]) / 1e9 : 0;
  return { count: stamps.length, span_s, wall_s, sim_hz: span_s > 0 ? (stamps.length - 1) / span_s : 0,
           wall_hz: stamps.length / wall_s, stamps };
}

/// A raw WebSocket client that completes the handshake, subscribes, and then never reads.
function slowClient(subscriptions) {
  return new Promise((resolve, reject) => {
    const socket = net.connect(port, "127.0.0.1");
    let head = "";
    socket.on("error", reject);
    socket.on("data", (d) => {
      head += d.toString("latin1");
      if (!head.includes("\r\n\r\n")) return;
      if (!head.startsWith("HTTP/1.1 101")) return reject(new Error(`slow client refused: ${head}`));
      socket.removeAllListeners("data");
      const payload = Buffer.from(JSON.stringify({ op: "subscribe", subscriptions }));
      const mask = Buffer.from([1, 2, 3, 4]);
      const header = payload.length < 126 ? Buffer.from([0x81, 0x80 | payload.length])
        : Buffer.from([0x81, 0x80 | 126, payload.length >> 8, payload.length & 0xff]);
      const masked = Buffer.from(payload.map((b, i) => b ^ mask[i % 4]));
      socket.write(Buffer.concat([header, mask, masked]), () => {
        socket.pause();  // never read again: the kernel buffers fill, then the bridge's queue
        resolve(socket);
      });
    });
    socket.write("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n" +
                 "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" +
                 "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n");
  });
}

async function main() {
  const state = await eventually("foxglove_bridge accepting on port " + port, async () => {
    if (launcherExited) throw new Error("ddc_launch exited");
    try { return await connect(); } catch { return null; }
  }, 120_000);
  assert.equal(state.ws.protocol, "foxglove.websocket.v1");
  await eventually("serverInfo", () => state.info, 10_000);
  for (const c of ["parameters", "parametersSubscribe", "services", "time"]) {
    assert.ok(state.info.capabilities.includes(c), `capability ${c} missing: ${state.info.capabilities}`);
  }
  assert.deepEqual(state.info.supportedEncodings, ["cdr"]);

  // 1. Every design topic advertised with a schema Foxglove's parser accepts.
  await eventually("every design topic advertised", () => kDesignTopics.every((t) => channelOf(state, t)), 60_000)
    .catch((e) => { throw new Error(`${e.message}; missing: ${kDesignTopics.filter((t) => !channelOf(state, t))}`); });
  for (const c of state.channels.values()) {
    assert.equal(c.encoding, "cdr", c.topic);
    assert.equal(c.schemaEncoding, "omgidl", c.topic);
    const definitions = parseIDL(c.schema);
    assert.ok(definitions.some((d) => d.name === c.schemaName), `${c.topic}: schema does not define ${c.schemaName}`);
    new MessageReader(c.schemaName, definitions);
  }
  console.log(`1. ${state.channels.size} channels advertised, every schema parsed (${kDesignTopics.length} design topics)`);

  // 2. vehicle/state at 50 Hz for 5 s of sim time, decoded; time messages follow `clock`.
  // 1.5 s wall = ~15 s sim at real_time_factor 10; at a lower factor, long enough for 5 s of sim time.
  const baselineMs = Math.max(1500, Math.ceil(6000 / Number(realTimeFactor)));
  const baseline = await measureVehicleState(state, baselineMs);
  assert.ok(baseline.span_s >= 5, `only ${baseline.span_s} s of vehicle/state sim time in ${baselineMs / 1000} s wall`);
  const t0 = baseline.stamps[0];
  const inFirst5s = baseline.stamps.filter((t) => t - t0 < 5_000_000_000n).length;
  assert.ok(inFirst5s >= 0.8 * 250, `${inFirst5s} vehicle/state samples in the first 5 s (50 Hz = 250)`);
  assert.ok(baseline.sim_hz > 45 && baseline.sim_hz < 55, `vehicle/state at ${baseline.sim_hz} Hz of sim time`);
  assert.ok(state.times.length > 0, "no time message");
  const lastTime = state.times[state.times.length - 1];
  const lastStamp = baseline.stamps[baseline.stamps.length - 1];
  assert.ok(lastTime > lastStamp - 5_000_000_000n && lastTime < lastStamp + 5_000_000_000n,
            `time ${lastTime} is not the stack's sim time (vehicle/state stamp ${lastStamp})`);
  console.log(`2. vehicle/state: ${inFirst5s} samples decoded in the first 5 s of sim time, ` +
              `${baseline.sim_hz.toFixed(1)} Hz sim, ${baseline.wall_hz.toFixed(0)} Hz wall`);

  // 3. Parameters: target_kmh and mode set through Foxglove, seen in controller/status.
  const statuses = [];
  subscribeDecoded(state, "controller/status", (s) => statuses.push(s));
  state.client.getParameters(["/controller.target_kmh", "/controller.mode"], "get1");
  const got = await eventually("getParameters reply", () => state.parameterValues.find((p) => p.id === "get1"), 20_000);
  assert.equal(got.parameters.find((p) => p.name === "/controller.target_kmh").type, "float64");
  state.client.subscribeParameterUpdates(["/controller.target_kmh"]);
  await sleep(200);  // the subscription is in before the set
  const target = 7.5;
  state.client.setParameters([{ name: "/controller.target_kmh", value: target, type: "float64" },
                              { name: "/controller.mode", value: "pid1" }], "set1");
  const set = await eventually("setParameters reply", () => state.parameterValues.find((p) => p.id === "set1"), 20_000);
  assert.equal(set.parameters.find((p) => p.name === "/controller.target_kmh").value, target);
  // parametersSubscribe: the change arrives unasked (from parameter_events), without an id.
  await eventually("a parameter update for /controller.target_kmh", () => state.parameterValues.some(
    (p) => p.id === undefined && p.parameters.some((q) => q.name === "/controller.target_kmh" && q.value === target)), 20_000);
  await eventually(`controller/status with target_kmh ${target} and mode pid1`,
                   () => statuses.some((s) => s.target_kmh === target && s.mode === "pid1"), 30_000);
  state.client.setParameters([{ name: "/controller.target_kmh", value: 1000, type: "float64" }], "set2");
  const rejected = await eventually("an error status for target_kmh 1000", () => state.statuses.find(
    (s) => s.level === 2 && s.message.includes("target_kmh = 1000")), 20_000);
  const after = await eventually("setParameters reply", () => state.parameterValues.find((p) => p.id === "set2"), 20_000);
  assert.equal(after.parameters.find((p) => p.name === "/controller.target_kmh").value, target, "a rejected set changed it");
  console.log(`3. target_kmh ${target} and mode pid1 seen in controller/status; rejected: "${rejected.message}"`);

  // 4. Services: e_stop called with Foxglove's encoder; rearm not offered.
  await eventually("services advertised", () => kTriggerServices.every((n) => serviceOf(state, n)), 20_000);
  assert.equal(serviceOf(state, "controller/rearm"), undefined, "controller/rearm advertised without allow_rearm");
  const eStop = serviceOf(state, "controller/e_stop");
  assert.equal(eStop.request.schemaEncoding, "omgidl");
  const writer = new MessageWriter(eStop.request.schemaName, parseIDL(eStop.request.schema));
  const request = writer.writeMessage({ id: { client_id: new Uint8Array(16), sequence_number: 0n } });
  state.client.sendServiceCallRequest({ serviceId: eStop.id, callId: 41, encoding: "cdr", data: request });
  const response = await eventually("e_stop response", () => state.responses.find((r) => r.callId === 41) ??
                                     (state.failures.length ? Promise.reject(new Error(state.failures[0].message)) : null), 20_000);
  const decoded = new MessageReader(eStop.response.schemaName, parseIDL(eStop.response.schema))
    .readMessage(new Uint8Array(response.data.buffer, response.data.byteOffset, response.data.byteLength));
  assert.equal(decoded.success, true, `e_stop: ${decoded.message}`);
  console.log(`4. ${state.services.size} services advertised; e_stop answered: "${decoded.message}"`);

  // 5. A client that never reads, subscribed to every channel, does not slow vehicle/state.
  const subscriptions = [...state.channels.values()].map((c, i) => ({ id: i, channelId: c.id }));
  const slow = await slowClient(subscriptions);
  await sleep(3000);  // its socket and queue fill
  const loaded = await measureVehicleState(state, 5000);
  const diagnostics = [];
  subscribeDecoded(state, "diagnostics", (d) => diagnostics.push(...d.status));
  const bridge = await eventually("foxglove_bridge diagnostics", () => diagnostics.find((s) => s.name === "foxglove_bridge" &&
    s.values.some((v) => v.key === "clients" && v.value === "2")), 20_000).catch(() => null);
  const dropped = bridge?.values.find((v) => v.key === "dropped_frames")?.value;
  slow.destroy();
  console.log(`5. with a client that never reads: vehicle/state ${loaded.sim_hz.toFixed(1)} Hz sim, ` +
              `${loaded.wall_hz.toFixed(0)} Hz wall (without it ${baseline.wall_hz.toFixed(0)} Hz wall); ` +
              `bridge dropped_frames ${dropped ?? "(no diagnostic)"}; load ${os.loadavg().map((l) => l.toFixed(1)).join(" ")}`);
  // Generous bounds (a loaded 2-core machine loses some best-effort samples whatever the client):
  // at least 70 % of the 50 Hz stream, and at least half the wall rate seen without the slow client.
  assert.ok(loaded.sim_hz > 0.7 * 50 && loaded.sim_hz < 55, `vehicle/state at ${loaded.sim_hz} Hz of sim time with a slow client`);
  assert.ok(loaded.wall_hz > 0.5 * baseline.wall_hz,
            `vehicle/state fell from ${baseline.wall_hz} to ${loaded.wall_hz} Hz wall with a slow client`);
  state.ws.close();
}

let code = 0;
try {
  await main();
  console.log("PASS");
} catch (error) {
  code = 1;
  console.error(`FAIL: ${error.stack ?? error}`);
  console.error(`--- ddc_launch output (last 6000 chars) ---\n${output.slice(-6000)}`);
}
await stopStack();
fs.rmSync(scratch, { recursive: true, force: true });
process.exit(code);
