// An exported .glb (stylemotion bake --gltf) checked by independent readers:
// the Khronos glTF validator (npm gltf-validator) must report no errors, and
// three.js's GLTFLoader, in headless Chromium, must load it and play it: every
// joint a bone, one clip as long as the bake, the feet moving as it plays and
// the root travelling, every joint where three.js's BVHLoader puts the same
// bake's BVH (written by the separate BVH recorder) within 1 mm at five
// frames, rendered to a screenshot.
//   node gltf_check.mjs GLB BVH VIEWER_DIR JOINTS FRAMES FPS SCREENSHOT
import { createRequire } from 'module';
import fs from 'fs';
import http from 'http';
import path from 'path';

const [glbPath, bvhPath, viewerDir, joints, frames, fps, screenshot] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(viewerDir), 'package.json'));
const validator = require('gltf-validator');
const { chromium } = require('playwright-core');
const CHROMIUM_ARGS = ['--no-sandbox', '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'];

const PAGE = `<!doctype html><html><body style="margin:0">
<script type="importmap">{"imports": {"three": "/three/build/three.module.js",
  "three/addons/": "/three/examples/jsm/"}}</script>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';
const gltf = await new GLTFLoader().loadAsync('/clip.glb');
const bvh = await new BVHLoader().loadAsync('/clip.bvh');
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf0f0f0);
scene.add(new THREE.HemisphereLight(0xffffff, 0x666666, 3));
scene.add(gltf.scene);
const bones = [];
gltf.scene.traverse((o) => { if (o.isBone) bones.push(o); });
const mixer = new THREE.AnimationMixer(gltf.scene);
const clip = gltf.animations[0];
mixer.clipAction(clip).play();
const where = (name) => {
  const v = new THREE.Vector3();
  gltf.scene.getObjectByName(name).getWorldPosition(v);
  return v.toArray();
};
const at = (t) => { mixer.setTime(t); gltf.scene.updateMatrixWorld(true);
  return { lfoot: where('lfoot'), root: where('root') }; };
const start = at(0), mid = at(clip.duration / 2);
// The same bake's BVH, played by three.js: the largest joint distance.
const bvhRoot = new THREE.Group();
bvhRoot.add(bvh.skeleton.bones[0]);
const bvhMixer = new THREE.AnimationMixer(bvhRoot);
bvhMixer.clipAction(bvh.clip).play();
let bvhError = 0, compared = 0;
for (const k of [0, 30, 60, 90, ${Number(frames) - 1}]) {
  mixer.setTime(k / ${Number(fps)}); gltf.scene.updateMatrixWorld(true);
  bvhMixer.setTime(k / ${Number(fps)}); bvhRoot.updateMatrixWorld(true);
  for (const bone of bones) {
    const other = bvh.skeleton.bones.find((b) => b.name === bone.name);
    if (!other) continue;
    const a = new THREE.Vector3(), b = new THREE.Vector3();
    bone.getWorldPosition(a); other.getWorldPosition(b);
    bvhError = Math.max(bvhError, a.distanceTo(b)); ++compared;
  }
}
mixer.setTime(clip.duration / 2); gltf.scene.updateMatrixWorld(true);
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setSize(480, 360);
document.body.appendChild(renderer.domElement);
const camera = new THREE.PerspectiveCamera(40, 480 / 360, 0.1, 100);
// From the side of the walk: perpendicular to the root's travel so far.
const [x, , z] = mid.root;
const dx = x - start.root[0], dz = z - start.root[2], d = Math.hypot(dx, dz) || 1;
camera.position.set(x - 3.2 * dz / d, 1.0, z + 3.2 * dx / d);
camera.lookAt(x, 0.9, z);
renderer.render(scene, camera);
window.result = { bones: bones.length, clips: gltf.animations.length,
  duration: clip.duration, start, mid,
  skinned: gltf.scene.getObjectByName('body')?.isSkinnedMesh === true,
  bvhError, compared };
</script></body></html>`;

function serve() {
  const three = path.join(path.resolve(viewerDir), 'node_modules', 'three');
  const server = http.createServer((req, res) => {
    const url = decodeURIComponent(req.url.split('?')[0]);
    let file = null, type = 'text/javascript';
    if (url === '/') { res.setHeader('Content-Type', 'text/html'); return res.end(PAGE); }
    if (url === '/clip.glb') { file = glbPath; type = 'model/gltf-binary'; }
    if (url === '/clip.bvh') { file = bvhPath; type = 'text/plain'; }
    if (url.startsWith('/three/') && !url.includes('..')) file = path.join(three, url.slice(7));
    if (!file || !fs.existsSync(file)) { res.statusCode = 404; return res.end(); }
    res.setHeader('Content-Type', type);
    res.end(fs.readFileSync(file));
  });
  return new Promise((ok) => server.listen(0, '127.0.0.1', () => ok(server)));
}

const failures = [];
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures.push(what); };

const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(glbPath)));
const issues = report.issues;
check(issues.numErrors === 0, `validator: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
  `${issues.numInfos} infos` + issues.messages.filter((m) => m.severity === 0)
    .slice(0, 5).map((m) => `\n  ${m.code} ${m.pointer}: ${m.message}`).join(''));

const server = await serve();
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
  args: CHROMIUM_ARGS });
try {
  const page = await browser.newPage({ viewport: { width: 480, height: 360 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
  await page.waitForFunction(() => window.result || null, null, { timeout: 20000 })
    .catch(() => {});
  const r = await page.evaluate(() => window.result);
  check(r && errors.length === 0, `three.js loaded it${errors.length ? ': ' + errors.join('; ') : ''}`);
  if (r) {
    const want = (Number(frames) - 1) / Number(fps);
    const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    check(r.bones === Number(joints) && r.skinned, `${r.bones} bones (want ${joints}), skinned body: ${r.skinned}`);
    check(r.clips === 1 && Math.abs(r.duration - want) < 1e-3, `one clip of ${r.duration.toFixed(3)} s (want ${want.toFixed(3)})`);
    check(dist(r.start.lfoot, r.mid.lfoot) > 0.3, `the left foot moved ${dist(r.start.lfoot, r.mid.lfoot).toFixed(2)} m by mid-clip`);
    check(dist(r.start.root, r.mid.root) > 0.5, `the root travelled ${dist(r.start.root, r.mid.root).toFixed(2)} m by mid-clip`);
    check(r.mid.lfoot[1] > -0.05 && r.mid.lfoot[1] < 0.6, `the left foot at ${r.mid.lfoot[1].toFixed(3)} m height`);
    check(r.compared >= 5 * r.bones && r.bvhError < 1e-3,
      `every joint within ${(r.bvhError * 1000).toFixed(3)} mm of the BVH's (${r.compared} compared)`);
  }
  await page.screenshot({ path: screenshot });
} finally {
  await browser.close();
  server.close();
}
console.log(`${failures.length === 0 ? 'gltf: passed' : `gltf: ${failures.length} failed`}`);
process.exit(failures.length === 0 ? 0 : 1);
