// An independent VMC receiver for `stylemotion vmc` (tests/client/vmc_test.sh):
// decodes the UDP packets with the npm `osc` package (not our encoder) and
// checks each frame's bundle: every Unity humanoid bone once, unit quaternions,
// /VMC/Ext/OK and /VMC/Ext/T, frame times 1/30 s apart and arriving at that
// pace, and the world positions rebuilt by chaining the bones' local
// transforms against the server's own (/StyleMotion/Bone/World) within 1 mm.
//   node vmc_check.js EXPECTED_FRAMES   (prints "listening on PORT" first)
const dgram = require('dgram');
const osc = require('osc');

// Unity's humanoid bones as the VMC stream names them, with their parents.
const PARENT = {
  Hips: null, Spine: 'Hips', Chest: 'Spine', UpperChest: 'Chest',
  Neck: 'UpperChest', Head: 'Neck',
  LeftShoulder: 'UpperChest', LeftUpperArm: 'LeftShoulder',
  LeftLowerArm: 'LeftUpperArm', LeftHand: 'LeftLowerArm',
  RightShoulder: 'UpperChest', RightUpperArm: 'RightShoulder',
  RightLowerArm: 'RightUpperArm', RightHand: 'RightLowerArm',
  LeftUpperLeg: 'Hips', LeftLowerLeg: 'LeftUpperLeg', LeftFoot: 'LeftLowerLeg',
  LeftToes: 'LeftFoot',
  RightUpperLeg: 'Hips', RightLowerLeg: 'RightUpperLeg',
  RightFoot: 'RightLowerLeg', RightToes: 'RightFoot',
};
const BONES = Object.keys(PARENT);

function mul(a, b) {  // quaternions [x, y, z, w]
  const [ax, ay, az, aw] = a, [bx, by, bz, bw] = b;
  return [aw * bx + ax * bw + ay * bz - az * by,
          aw * by - ax * bz + ay * bw + az * bx,
          aw * bz + ax * by - ay * bx + az * bw,
          aw * bw - ax * bx - ay * by - az * bz];
}
function rotate(q, v) {
  const p = mul(mul(q, [v[0], v[1], v[2], 0]), [-q[0], -q[1], -q[2], q[3]]);
  return [p[0], p[1], p[2]];
}

// One bundle -> {root, bones: name -> {p, q}, world: name -> p, ok, t}.
function decodeFrame(packet) {
  const frame = {bones: {}, world: {}, ok: 0, t: null, root: null, dup: []};
  for (const m of packet.packets || [packet]) {
    const a = m.args.map((x) => x.value);
    if (m.address === '/VMC/Ext/Bone/Pos') {
      if (frame.bones[a[0]]) frame.dup.push(a[0]);
      frame.bones[a[0]] = {p: a.slice(1, 4), q: a.slice(4, 8)};
    } else if (m.address === '/VMC/Ext/Root/Pos') {
      frame.root = {p: a.slice(1, 4), q: a.slice(4, 8)};
    } else if (m.address === '/StyleMotion/Bone/World') {
      frame.world[a[0]] = a.slice(1, 4);
    } else if (m.address === '/VMC/Ext/OK') {
      frame.ok = a[0];
    } else if (m.address === '/VMC/Ext/T') {
      frame.t = a[0];
    }
  }
  return frame;
}

// Chains the bones from the root; returns the largest distance (m) to the
// server's world positions.
function rebuildError(frame) {
  const world = {};
  let worst = 0;
  for (const name of BONES) {  // parents come first in BONES
    const local = frame.bones[name];
    const parent = PARENT[name] ? world[PARENT[name]] : frame.root;
    const offset = rotate(parent.q, local.p);
    world[name] = {p: parent.p.map((x, i) => x + offset[i]),
                   q: mul(parent.q, local.q)};
    const want = frame.world[name];
    worst = Math.max(worst, Math.hypot(...world[name].p.map((x, i) => x - want[i])));
  }
  return worst;
}

function check(frames, arrivals, expected) {
  const failures = [];
  if (frames.length < expected) failures.push(`${frames.length} frames, expected ${expected}`);
  let worst = 0, worstQuat = 0;
  frames.forEach((f, k) => {
    const missing = BONES.filter((b) => !f.bones[b] || !f.world[b]);
    if (missing.length || f.dup.length || Object.keys(f.bones).length !== BONES.length) {
      failures.push(`frame ${k}: bones missing ${missing} or repeated ${f.dup}`);
      return;
    }
    if (f.ok !== 1 || f.t === null || !f.root) failures.push(`frame ${k}: no OK, T or Root/Pos`);
    for (const b of BONES) worstQuat = Math.max(worstQuat, Math.abs(Math.hypot(...f.bones[b].q) - 1));
    worst = Math.max(worst, rebuildError(f));
    if (k > 0 && Math.abs(f.t - frames[k - 1].t - 1 / 30) > 1e-4) {
      failures.push(`frame ${k}: T ${f.t} after ${frames[k - 1].t}, not 1/30 s on`);
    }
  });
  const gaps = arrivals.slice(1).map((t, i) => t - arrivals[i]).sort((a, b) => a - b);
  const median = gaps.length ? gaps[Math.floor(gaps.length / 2)] : 0;
  if (worstQuat > 1e-4) failures.push(`a quaternion is ${worstQuat} off unit length`);
  if (worst > 1e-3) failures.push(`rebuilt world positions are up to ${(worst * 1000).toFixed(3)} mm off`);
  if (Math.abs(median - 1000 / 30) > 0.2 * 1000 / 30) failures.push(`median arrival gap ${median.toFixed(1)} ms`);
  console.log(`vmc: ${frames.length} frames, ${BONES.length} bones each, rebuilt world ` +
              `positions within ${(worst * 1000).toFixed(3)} mm, quaternions within ${worstQuat.toExponential(1)} ` +
              `of unit, median arrival gap ${median.toFixed(1)} ms`);
  for (const f of failures.slice(0, 10)) console.log(`FAIL ${f}`);
  return failures.length === 0;
}

const expected = Number(process.argv[2] || 60);
const frames = [], arrivals = [];
const socket = dgram.createSocket('udp4');
let idle = null;
function finish() {
  socket.close();
  process.exit(check(frames, arrivals, expected) ? 0 : 1);
}
socket.on('message', (msg) => {
  arrivals.push(performance.now());
  frames.push(decodeFrame(osc.readPacket(new Uint8Array(msg), {metadata: true})));
  clearTimeout(idle);
  idle = setTimeout(finish, 1500);  // the stream has ended
});
socket.bind(0, '127.0.0.1', () => console.log(`listening on ${socket.address().port}`));
setTimeout(finish, 60000);
