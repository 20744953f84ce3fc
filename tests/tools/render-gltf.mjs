#!/usr/bin/env node
// Renders kiln's glTF previews in headless Chromium with three.js, the way a
// person would look at them, and checks what a glance cannot: that each file
// loads without an error, draws something, and has the bounds the bake
// reported.
//
//   npm ci --prefix tests/tools && npm ci --prefix baker/cli/viewer   # once
//   node tests/tools/render-gltf.mjs --report REPORT.json [--report ...] --out PNG_DIR
//   node tests/tools/render-gltf.mjs --reports-dir DIR --out PNG_DIR
//
// --reports-dir finds every report.json below DIR. Every .glb or .gltf file
// of an export that has "bounds", and every project's "scene", is rendered
// to a PNG in PNG_DIR named after its path (plain-demo-ball.png for
// .../plain/demo/ball.glb), a picture to look at when a check fails.
//
// Exit status: 0 when every file passes, 1 when one fails, 2 on bad usage,
//              3 when playwright-core, three or /usr/bin/chromium is missing.

import { existsSync, statSync } from 'node:fs';
import { mkdir, readFile, readdir, writeFile } from 'node:fs/promises';
import http from 'node:http';
import path from 'node:path';

import { keepInside, launch, requireBrowser, threeDir } from './browser.mjs';

const EXIT_FAILED = 1;
const EXIT_USAGE = 2;

const WIDTH = 320;
const HEIGHT = 240;
// A preview that covers less than this share of the picture is taken as blank.
const MIN_COVERAGE = 0.01;

function usage() {
  return [
    'usage: node render-gltf.mjs (--report REPORT.json | --reports-dir DIR)... --out PNG_DIR',
    '',
    'Renders each glTF preview a kiln bake report lists (exports with bounds,',
    'project scenes) in headless Chromium and checks it loads, is not blank',
    'and matches the reported bounds.',
  ].join('\n');
}

function parseArgs(argv) {
  const a = { reports: [], reportDirs: [], out: null };
  for (let i = 0; i < argv.length; i++) {
    const k = argv[i];
    const v = argv[i + 1];
    if ((k === '--report' || k === '--reports-dir' || k === '--out') && v === undefined) {
      return null;
    }
    if (k === '--report') a.reports.push(v), i++;
    else if (k === '--reports-dir') a.reportDirs.push(v), i++;
    else if (k === '--out') (a.out = v), i++;
    else return null;
  }
  if (!a.out || a.reports.length + a.reportDirs.length === 0) return null;
  return a;
}

async function findReports(dir) {
  const found = [];
  for (const e of await readdir(dir, { withFileTypes: true, recursive: true })) {
    if (e.isFile() && e.name === 'report.json') found.push(path.join(e.parentPath ?? e.path, e.name));
  }
  return found.sort();
}

// A report names files as the bake was told to write them: absolute, or
// relative to where kiln ran, which is usually not here. The report sits
// beside its outputs in every layout kiln's tests use, so that is the
// fallback.
function resolveOutput(p, reportPath) {
  if (path.isAbsolute(p)) return p;
  if (existsSync(p)) return path.resolve(p);
  return path.join(path.dirname(reportPath), path.basename(p));
}

function isGltf(p) {
  return /\.(glb|gltf)$/i.test(p);
}

async function collectTargets(reportPath) {
  const report = JSON.parse(await readFile(reportPath, 'utf8'));
  const targets = [];
  for (const e of report.exports ?? []) {
    if (!e.bounds) continue;
    for (const f of e.files ?? []) {
      if (!isGltf(f.path)) continue;
      targets.push({ file: resolveOutput(f.path, reportPath), bounds: e.bounds, what: `export ${e.name}` });
    }
  }
  for (const p of report.projects ?? []) {
    if (!p.scene?.bounds) continue;
    targets.push({
      file: resolveOutput(p.scene.path, reportPath),
      bounds: p.scene.bounds,
      what: `scene of ${p.name ?? p.project ?? '?'}`,
    });
  }
  return targets;
}

const CONTENT_TYPES = {
  '.glb': 'model/gltf-binary',
  '.gltf': 'model/gltf+json',
  '.bin': 'application/octet-stream',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.jpeg': 'image/jpeg',
  '.webp': 'image/webp',
  '.ktx2': 'image/ktx2',
  '.js': 'text/javascript',
  '.mjs': 'text/javascript',
  '.wasm': 'application/wasm',
  '.html': 'text/html; charset=utf-8',
  '.json': 'application/json',
};

const PAGE = `<!doctype html>
<html>
<head>
<meta charset="utf-8">
<link rel="icon" href="data:,">
<script type="importmap">
{ "imports": { "three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/" } }
</script>
<style>html, body { margin: 0; background: #808080; } canvas { display: block; }</style>
</head>
<body>
<canvas id="view" width="${WIDTH}" height="${HEIGHT}"></canvas>
<script type="module" src="/render.js"></script>
</body>
</html>
`;

// Runs in the page: window.kilnRender(url) loads one file and describes it.
const PAGE_SCRIPT = `
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';

const W = ${WIDTH}, H = ${HEIGHT};
const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(W, H, false);

const draco = new DRACOLoader();
draco.setDecoderPath('/three/examples/jsm/libs/draco/');
const loader = new GLTFLoader();
loader.setDRACOLoader(draco);
loader.setMeshoptDecoder(MeshoptDecoder);

function pixels() {
  const gl = renderer.getContext();
  const px = new Uint8Array(W * H * 4);
  gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, px);
  return px;
}

function counts(root) {
  let triangles = 0, lines = 0, points = 0;
  root.traverse((o) => {
    const g = o.geometry;
    if (!g || !g.attributes.position) return;
    const n = g.index ? g.index.count : g.attributes.position.count;
    if (o.isMesh) triangles += Math.floor(n / 3);
    else if (o.isLineSegments) lines += Math.floor(n / 2);
    else if (o.isLineLoop) lines += n;
    else if (o.isLine) lines += Math.max(0, n - 1);
    else if (o.isPoints) points += n;
  });
  return { triangles, lines, points };
}

window.kilnRender = async (url) => {
  const gltf = await loader.loadAsync(url);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x808080);
  const camera = new THREE.PerspectiveCamera(40, W / H, 0.01, 1000);
  // The background alone, rendered the same way, is what "blank" looks like.
  renderer.render(scene, camera);
  const empty = pixels();

  scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 2));
  const sun = new THREE.DirectionalLight(0xffffff, 2);
  sun.position.set(3, 5, 4);
  scene.add(sun);
  const model = gltf.scene;
  scene.add(model);
  scene.updateMatrixWorld(true);
  const box = new THREE.Box3().setFromObject(model, true);

  if (!box.isEmpty()) {
    const center = box.getCenter(new THREE.Vector3());
    const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1e-6);
    const dist = radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.1;
    camera.position.copy(center).add(new THREE.Vector3(1, 0.8, 1.2).normalize().multiplyScalar(dist));
    camera.near = Math.max(dist - radius * 2, dist * 1e-3);
    camera.far = dist + radius * 2;
    camera.updateProjectionMatrix();
    camera.lookAt(center);
    sun.position.copy(camera.position).add(new THREE.Vector3(0, radius, 0));
  }
  renderer.render(scene, camera);
  const drawn = pixels();
  let covered = 0;
  for (let i = 0; i < drawn.length; i += 4) {
    if (Math.abs(drawn[i] - empty[i]) > 2 || Math.abs(drawn[i + 1] - empty[i + 1]) > 2 ||
        Math.abs(drawn[i + 2] - empty[i + 2]) > 2) covered++;
  }
  const result = {
    box: box.isEmpty() ? null : { min: box.min.toArray(), max: box.max.toArray() },
    ...counts(model),
    coverage: covered / (W * H),
    png: canvas.toDataURL('image/png'),
  };
  model.traverse((o) => {
    o.geometry?.dispose();
    for (const m of [o.material ?? []].flat()) {
      for (const v of Object.values(m)) if (v?.isTexture) v.dispose();
      m.dispose();
    }
  });
  return result;
};
window.kilnReady = true;
`;

// no-cache, not no-store: Chromium reports a no-store response that the page
// reads as a stream (three's FileLoader does) as aborted now and then, though
// the page got every byte.
function send(res, status, type, body) {
  const bytes = Buffer.from(body);
  res.writeHead(status, { 'Content-Type': type, 'Content-Length': bytes.length, 'Cache-Control': 'no-cache' });
  res.end(bytes);
}

// Serves the page, the three package and each target's own folder (under
// /files/<folder index>/), and nothing else.
function startServer(fileDirs) {
  const server = http.createServer(async (req, res) => {
    try {
      const url = new URL(req.url, 'http://127.0.0.1');
      const parts = url.pathname.split('/').slice(1).map(decodeURIComponent);
      if (req.method !== 'GET') return send(res, 405, 'text/plain', 'method not allowed\n');
      if (url.pathname === '/') return send(res, 200, CONTENT_TYPES['.html'], PAGE);
      if (url.pathname === '/render.js') return send(res, 200, CONTENT_TYPES['.js'], PAGE_SCRIPT);
      let root = null;
      let rest = [];
      if (parts[0] === 'three') [root, rest] = [threeDir, parts.slice(1)];
      else if (parts[0] === 'files' && /^\d+$/.test(parts[1] ?? '') && Number(parts[1]) < fileDirs.length) {
        [root, rest] = [fileDirs[Number(parts[1])], parts.slice(2)];
      }
      if (!root || rest.length === 0 || rest.some((p) => p === '' || p === '.' || p === '..' || /[\\/\0]/.test(p))) {
        return send(res, 404, 'text/plain', 'not found\n');
      }
      const file = path.join(root, ...rest);
      if (!statSync(file, { throwIfNoEntry: false })?.isFile()) return send(res, 404, 'text/plain', 'not found\n');
      const type = CONTENT_TYPES[path.extname(file).toLowerCase()] ?? 'application/octet-stream';
      send(res, 200, type, await readFile(file));
    } catch (err) {
      send(res, 500, 'text/plain', `${err.message}\n`);
    }
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));
  });
}

function checkBounds(got, want) {
  if (!got) return 'the scene is empty (no bounds)';
  let extent = 0;
  for (let i = 0; i < 3; i++) extent = Math.max(extent, want.max[i] - want.min[i]);
  const tol = 1e-3 * extent + 1e-5;
  for (const k of ['min', 'max']) {
    for (let i = 0; i < 3; i++) {
      if (!(Math.abs(got[k][i] - want[k][i]) <= tol)) {
        const fmt = (v) => `[${v.map((x) => +x.toPrecision(6)).join(', ')}]`;
        return `bounds ${fmt(got.min)}..${fmt(got.max)} differ from the report's ` +
          `${fmt(want.min)}..${fmt(want.max)} (tolerance ${tol.toPrecision(3)})`;
      }
    }
  }
  return null;
}

// Pictures are named after the file's path below the folder all targets
// share (plain-demo-ball.png; a .gltf beside a .glb of the same name gets
// plain-demo-ball.gltf.png), since bakes of variants reuse file names.
function pngNames(files) {
  const dirs = files.map((f) => path.dirname(f).split(path.sep));
  let common = dirs[0];
  for (const d of dirs) {
    let i = 0;
    while (i < common.length && i < d.length && common[i] === d[i]) i++;
    common = common.slice(0, i);
  }
  const used = new Set();
  return files.map((f) => {
    const rel = f.split(path.sep).slice(common.length).join('-').replace(/\.(glb|gltf)$/i, '');
    let name = `${rel}.png`;
    if (used.has(name)) name = `${rel}${path.extname(f)}.png`;
    for (let i = 2; used.has(name); i++) name = `${rel}-${i}.png`;
    used.add(name);
    return name;
  });
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  if (!args) {
    console.error(usage());
    process.exit(EXIT_USAGE);
  }

  const chromium = await requireBrowser('render-gltf');

  const reports = [...args.reports];
  for (const d of args.reportDirs) reports.push(...(await findReports(d)));
  const targets = [];
  for (const r of reports) targets.push(...(await collectTargets(r)));
  if (targets.length === 0) {
    console.error(`render-gltf: no glTF preview with bounds in ${reports.length} report(s)`);
    process.exit(EXIT_FAILED);
  }
  await mkdir(args.out, { recursive: true });

  const dirs = [...new Set(targets.map((t) => path.dirname(t.file)))];
  const server = await startServer(dirs);
  const origin = `http://127.0.0.1:${server.address().port}`;
  let browser;
  let failures = 0;
  try {
    browser = await launch(chromium, { width: WIDTH, height: HEIGHT });
    const { context } = browser;
    const outside = [];
    await keepInside(context, origin, (u) => outside.push(u));

    // One page renders every file in turn, so that three.js and its shaders
    // load once; a file that fails gets a fresh page for the next one.
    let page = null;
    let problems = [];
    const openPage = async () => {
      const p = await context.newPage();
      p.on('console', (m) => {
        if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
      });
      p.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
      p.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} (${r.failure()?.errorText})`));
      await p.goto(`${origin}/`);
      await p.waitForFunction(() => window.kilnReady === true, null, { timeout: 30000 });
      return p;
    };
    const names = pngNames(targets.map((t) => t.file));
    for (const [n, t] of targets.entries()) {
      problems = [];
      const before = outside.length;
      let result = null;
      try {
        if (!existsSync(t.file)) throw new Error('file not found');
        page ??= await openPage();
        const url = `/files/${dirs.indexOf(path.dirname(t.file))}/${encodeURIComponent(path.basename(t.file))}`;
        result = await page.evaluate((u) => window.kilnRender(u), url);
      } catch (err) {
        problems.push(`load failed: ${err.message.split('\n')[0]}`);
      }
      for (const u of outside.slice(before)) problems.push(`request outside the test server: ${u}`);
      let summary = '';
      if (result) {
        const png = names[n];
        await writeFile(path.join(args.out, png), Buffer.from(result.png.split(',')[1], 'base64'));
        const b = checkBounds(result.box, t.bounds);
        if (b) problems.push(b);
        if (result.coverage < MIN_COVERAGE) {
          problems.push(`blank picture: ${(result.coverage * 100).toFixed(2)}% of pixels drawn (need ${MIN_COVERAGE * 100}%)`);
        }
        summary = `${result.triangles} triangles, ${result.lines} lines, ${(result.coverage * 100).toFixed(1)}% drawn -> ${png}`;
      }
      // Closing the page aborts whatever the network layer still holds, such
      // as a response the page has read but not yet reported finished: only
      // what went wrong before that counts.
      const found = [...problems];
      if (found.length && page) {
        await page.close();
        page = null;
      }
      if (found.length) {
        failures++;
        console.log(`fail ${t.file} (${t.what}): ${found.join('; ')}`);
      } else {
        console.log(`ok   ${t.file} (${t.what}): ${summary}`);
      }
    }
  } finally {
    await browser?.close();
    server.close();
  }
  const passed = targets.length - failures;
  console.log(`render-gltf: pictures in ${args.out}`);
  console.log(`render-gltf: ${passed} passed, ${failures} failed`);
  process.exit(failures ? EXIT_FAILED : 0);
}

await main();
