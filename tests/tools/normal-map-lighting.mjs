#!/usr/bin/env node
// Checks that a normal map kiln bakes lights the way a real viewer shows it:
// renders, in headless Chromium with three.js, a quad whose normal map is
// kiln's texture.normals of one horizontal ridge (a bright band across the
// middle of a height map), lit from above, and checks that the ridge's upper
// slope is brighter than its lower slope. kiln's TANGENT attribute decides
// the bitangent's direction (glTF: cross(normal, tangent.xyz) * w), so a
// wrong handedness turns the ridge into a groove.
//
//   npm ci --prefix tests/tools && npm ci --prefix baker/cli/viewer   # once
//   node tests/tools/normal-map-lighting.mjs --report REPORT.json [--export NAME] --out PNG_DIR
//
// REPORT.json is the report of a plain bake (no --preview-draco) of
// tests/data/projects/normal-map-lighting.kiln.json; NAME (default: ridge) is
// the export whose .glb is rendered. The quad must face +Z, centred on its
// bounds, with the ridge along X through the middle. The same .glb is rendered
// three ways, each picture left in PNG_DIR:
//
//   tangents     as baked: the upper slope must be clearly brighter;
//   no-tangents  TANGENT removed from the file, so three.js derives the frame
//                from the UVs (and flips normalScale.y itself, as glTF asks):
//                must show the same picture as `tangents`;
//   flipped-w    every tangent's w negated: a self-check that the comparisons
//                can fail, its slopes must swap and its picture must differ.
//
// Exit status: 0 when every check passes, 1 when one fails, 2 on bad usage,
//              3 when playwright-core, three or /usr/bin/chromium is missing.

import { existsSync } from 'node:fs';
import { mkdir, readFile, writeFile } from 'node:fs/promises';
import http from 'node:http';
import path from 'node:path';

import {
  keepInside,
  launch,
  listenOnLoopback,
  plainParts,
  requireBrowser,
  resolveOutput,
  send,
  threeDir,
} from './browser.mjs';

const EXIT_FAILED = 1;
const EXIT_USAGE = 2;

const SIZE = 256;

// Where the slopes are, as fractions of the quad's height from its centre
// line: the project's ridge is a gaussian with sigma 0.12 of the texture, so
// its slopes are steepest 0.12 above and below the middle and flat again past
// about 0.3. The bands skip the ridge's top (flat, lit like the rest) and the
// outer tenth of the width on either side, so that no band pixel falls off
// the quad.
const SLOPE_BAND = [0.03, 0.24];
const X_BAND = 0.4;

// Mean brightness (0..255 sRGB) by which the lit slope must beat the other.
// Lit from (0, 1, 0.6), a slope tilted ~30 degrees by the map faces the light
// (N.L ~0.9) while the other turns away from it (~0, only the ambient light
// left). Measured (SwiftShader): the bands are ~200 and ~105, ~95 apart either
// way round; 40 leaves room for other renderers and still refuses a flat or
// much weakened map.
const MIN_SLOPE_CONTRAST = 40;

// The picture with kiln's tangents against three.js's own frame from the
// UVs: both are exact for a flat quad, so they differ only by rounding (the
// derivative frame is per pixel, the attribute's interpolated). Measured
// (SwiftShader): right-handed tangents give exactly the no-tangent picture,
// while tangents of the wrong handedness differ by ~40 levels on average and
// on ~57% of the pixels. The limits leave room for a GPU's rounding and sit
// far from the wrong picture.
const MAX_MEAN_ABS_DIFF = 1.5;
const PIXEL_DIFF_LEVELS = 8;
const MAX_DIFFERING_SHARE = 0.01;

function usage() {
  return [
    'usage: node normal-map-lighting.mjs --report REPORT.json [--export NAME] --out PNG_DIR',
    '',
    'Renders the normal-mapped ridge quad of a kiln bake lit from above in',
    'headless Chromium with three.js and checks that its upper slope is the',
    'brighter one, with and without the baked tangents.',
  ].join('\n');
}

function parseArgs(argv) {
  const a = { report: null, exportName: 'ridge', out: null };
  for (let i = 0; i < argv.length; i += 2) {
    const [k, v] = [argv[i], argv[i + 1]];
    if (v === undefined) return null;
    if (k === '--report') a.report = v;
    else if (k === '--export') a.exportName = v;
    else if (k === '--out') a.out = v;
    else return null;
  }
  return a.report && a.out ? a : null;
}


// --- GLB rewriting: the variants are made from the baked file's own bytes.

const GLB_MAGIC = 0x46546c67;
const CHUNK_JSON = 0x4e4f534a;
const CHUNK_BIN = 0x004e4942;

function parseGlb(buf) {
  if (buf.length < 20 || buf.readUInt32LE(0) !== GLB_MAGIC) throw new Error('not a GLB file');
  let json = null;
  let bin = null;
  for (let at = 12; at + 8 <= buf.length;) {
    const len = buf.readUInt32LE(at);
    const type = buf.readUInt32LE(at + 4);
    const data = buf.subarray(at + 8, at + 8 + len);
    if (type === CHUNK_JSON) json = JSON.parse(data.toString('utf8'));
    else if (type === CHUNK_BIN) bin = Buffer.from(data);
    at += 8 + len;
  }
  if (!json) throw new Error('GLB without a JSON chunk');
  return { json, bin };
}

function buildGlb({ json, bin }) {
  const pad = (b, byte) => Buffer.concat([b, Buffer.alloc((4 - (b.length % 4)) % 4, byte)]);
  const jsonBytes = pad(Buffer.from(JSON.stringify(json), 'utf8'), 0x20);
  const chunks = [jsonBytes, bin ? pad(bin, 0) : null].filter(Boolean);
  const types = [CHUNK_JSON, CHUNK_BIN];
  const total = 12 + chunks.reduce((n, c) => n + 8 + c.length, 0);
  const out = Buffer.alloc(total);
  out.writeUInt32LE(GLB_MAGIC, 0);
  out.writeUInt32LE(2, 4);
  out.writeUInt32LE(total, 8);
  let at = 12;
  chunks.forEach((c, i) => {
    out.writeUInt32LE(c.length, at);
    out.writeUInt32LE(types[i], at + 4);
    c.copy(out, at + 8);
    at += 8 + c.length;
  });
  return out;
}

function primitives(json) {
  return (json.meshes ?? []).flatMap((m) => m.primitives ?? []);
}

function tangentAccessors(json) {
  const ids = new Set();
  for (const p of primitives(json)) {
    if (p.attributes?.TANGENT !== undefined) ids.add(p.attributes.TANGENT);
  }
  return [...ids];
}

// Only the primitives stop naming TANGENT; the accessor stays, unused, which
// a loader ignores.
function withoutTangents(glb) {
  const g = structuredClone(glb);
  for (const p of primitives(g.json)) delete p.attributes.TANGENT;
  return g;
}

// w of every tangent negated in the binary chunk: float or, under
// KHR_mesh_quantization, normalised 8- or 16-bit integers (a signed normalised
// integer's negation is exact).
function withNegatedW(glb) {
  const g = { json: glb.json, bin: Buffer.from(glb.bin) };
  const sizes = { 5126: 4, 5122: 2, 5120: 1 };
  for (const id of tangentAccessors(g.json)) {
    const acc = g.json.accessors[id];
    const view = g.json.bufferViews[acc.bufferView];
    const size = sizes[acc.componentType];
    if (acc.type !== 'VEC4' || !size || acc.sparse || view.buffer !== 0) {
      throw new Error(`TANGENT accessor ${id} is not a plain VEC4 of float, short or byte`);
    }
    const stride = view.byteStride ?? 4 * size;
    const base = (view.byteOffset ?? 0) + (acc.byteOffset ?? 0);
    for (let i = 0; i < acc.count; i++) {
      const at = base + i * stride + 3 * size;
      if (size === 4) g.bin.writeFloatLE(-g.bin.readFloatLE(at), at);
      else if (size === 2) g.bin.writeInt16LE(-g.bin.readInt16LE(at), at);
      else g.bin.writeInt8(-g.bin.readInt8(at), at);
    }
  }
  return g;
}

// --- The page.

const PAGE = `<!doctype html>
<html>
<head>
<meta charset="utf-8">
<link rel="icon" href="data:,">
<script type="importmap">
{ "imports": { "three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/" } }
</script>
<style>html, body { margin: 0; background: #000; } canvas { display: block; }</style>
</head>
<body>
<canvas id="view" width="${SIZE}" height="${SIZE}"></canvas>
<script type="module" src="/render.js"></script>
</body>
</html>
`;

// Runs in the page: window.kilnLight(url, bounds, bands) renders one file
// lit from above and measures the two slope bands.
const PAGE_SCRIPT = `
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const S = ${SIZE};
const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(S, S, false);
const loader = new GLTFLoader();

function pixels() {
  const gl = renderer.getContext();
  const px = new Uint8Array(S * S * 4);
  gl.readPixels(0, 0, S, S, gl.RGBA, gl.UNSIGNED_BYTE, px);
  return px;
}

// Mean of (R + G + B) / 3 over a rectangle given in world units on the
// quad's plane; readPixels rows run bottom to top.
function bandMean(px, camera, x0, x1, y0, y1, z) {
  const a = new THREE.Vector3(x0, y0, z).project(camera);
  const b = new THREE.Vector3(x1, y1, z).project(camera);
  const cols = [a.x, b.x].map((v) => Math.round((v * 0.5 + 0.5) * S)).sort((p, q) => p - q);
  const rows = [a.y, b.y].map((v) => Math.round((v * 0.5 + 0.5) * S)).sort((p, q) => p - q);
  let sum = 0, n = 0;
  for (let r = rows[0]; r < rows[1]; r++) {
    for (let c = cols[0]; c < cols[1]; c++) {
      const i = (r * S + c) * 4;
      sum += (px[i] + px[i + 1] + px[i + 2]) / 3;
      n++;
    }
  }
  return { mean: n ? sum / n : NaN, pixels: n };
}

window.kilnLight = async (url, bounds, bands) => {
  const gltf = await loader.loadAsync(url);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x000000);
  // A little ambient light keeps the slope facing away from the sun above
  // black, so that the pictures also differ there when a frame is wrong.
  scene.add(new THREE.AmbientLight(0xffffff, 0.4));
  const sun = new THREE.DirectionalLight(0xffffff, 2.5);
  scene.add(sun);
  scene.add(sun.target);
  const model = gltf.scene;
  scene.add(model);

  const min = new THREE.Vector3(...bounds.min), max = new THREE.Vector3(...bounds.max);
  const center = min.clone().add(max).multiplyScalar(0.5);
  const half = Math.max(max.x - min.x, max.y - min.y) / 2;
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  const dist = half * 1.1 / Math.tan(THREE.MathUtils.degToRad(20));
  camera.position.set(center.x, center.y, max.z + dist);
  camera.near = dist / 10;
  camera.far = dist * 10;
  camera.updateProjectionMatrix();
  camera.lookAt(center);
  // From above (+Y), somewhat towards the viewer (+Z).
  sun.position.copy(center).add(new THREE.Vector3(0, 1, 0.6));
  sun.target.position.copy(center);

  const meshes = [];
  model.traverse((o) => {
    if (!o.isMesh) return;
    const m = o.material;
    meshes.push({
      tangent: o.geometry.attributes.tangent !== undefined,
      material: m.type,
      normalMap: Boolean(m.normalMap),
      normalScale: m.normalScale ? m.normalScale.toArray() : null,
    });
  });
  renderer.render(scene, camera);
  const px = pixels();
  const h = max.y - min.y, w = max.x - min.x;
  const x0 = center.x - w * bands.x, x1 = center.x + w * bands.x;
  const upper = bandMean(px, camera, x0, x1, center.y + h * bands.slope[0], center.y + h * bands.slope[1], max.z);
  const lower = bandMean(px, camera, x0, x1, center.y - h * bands.slope[1], center.y - h * bands.slope[0], max.z);
  let bin = '';
  for (let i = 0; i < px.length; i += 0x8000) bin += String.fromCharCode(...px.subarray(i, i + 0x8000));
  model.traverse((o) => {
    o.geometry?.dispose();
    for (const m of [o.material ?? []].flat()) {
      for (const v of Object.values(m)) if (v?.isTexture) v.dispose();
      m.dispose();
    }
  });
  return { meshes, upper, lower, rgba: btoa(bin), png: canvas.toDataURL('image/png') };
};
window.kilnReady = true;
`;


const TYPES = { '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json' };

// Serves the page, the three package and the variants (/glb/<name>.glb), and
// nothing else.
function startServer(glbs) {
  const server = http.createServer(async (req, res) => {
    try {
      const url = new URL(req.url, 'http://127.0.0.1');
      if (req.method !== 'GET') return send(res, 405, 'text/plain', 'method not allowed\n');
      if (url.pathname === '/') return send(res, 200, 'text/html; charset=utf-8', PAGE);
      if (url.pathname === '/render.js') return send(res, 200, TYPES['.js'], PAGE_SCRIPT);
      const glb = /^\/glb\/([\w-]+)\.glb$/.exec(url.pathname);
      if (glb && glbs.has(glb[1])) return send(res, 200, 'model/gltf-binary', glbs.get(glb[1]));
      const rest = url.pathname.split('/').slice(1).map(decodeURIComponent);
      if (rest[0] === 'three' && plainParts(rest.slice(1))) {
        const file = path.join(threeDir, ...rest.slice(1));
        if (existsSync(file)) {
          return send(res, 200, TYPES[path.extname(file)] ?? 'application/octet-stream', await readFile(file));
        }
      }
      send(res, 404, 'text/plain', 'not found\n');
    } catch (err) {
      send(res, 500, 'text/plain', `${err.message}\n`);
    }
  });
  return listenOnLoopback(server);
}

function compare(a, b) {
  let sum = 0;
  let differing = 0;
  const n = a.length / 4;
  for (let i = 0; i < a.length; i += 4) {
    let worst = 0;
    for (let c = 0; c < 3; c++) {
      const d = Math.abs(a[i + c] - b[i + c]);
      sum += d;
      worst = Math.max(worst, d);
    }
    if (worst > PIXEL_DIFF_LEVELS) differing++;
  }
  return { meanAbs: sum / (3 * n), differingShare: differing / n };
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  if (!args) {
    console.error(usage());
    process.exit(EXIT_USAGE);
  }
  const chromium = await requireBrowser('normal-map-lighting');

  const fail = (msg) => {
    console.error(`normal-map-lighting: ${msg}`);
    process.exit(EXIT_FAILED);
  };
  const report = JSON.parse(await readFile(args.report, 'utf8'));
  const exp = (report.exports ?? []).find((e) => e.name === args.exportName);
  if (!exp) fail(`${args.report} has no export ${args.exportName}`);
  const glbFile = (exp.files ?? []).map((f) => f.path).find((p) => /\.glb$/i.test(p));
  if (!glbFile || !exp.bounds) fail(`export ${args.exportName} has no .glb preview with bounds`);
  const file = resolveOutput(glbFile, args.report);
  const baked = parseGlb(await readFile(file));
  if ((baked.json.extensionsUsed ?? []).includes('KHR_draco_mesh_compression')) {
    fail(`${file} is Draco-compressed; bake without --preview-draco so its tangents can be rewritten`);
  }
  if (tangentAccessors(baked.json).length === 0) {
    fail(`${file} has no TANGENT attribute: the export must store tangents (mesh.tangents, "vertex" attributes)`);
  }
  const variants = [
    ['tangents', baked],
    ['no-tangents', withoutTangents(baked)],
    ['flipped-w', withNegatedW(baked)],
  ];
  const glbs = new Map(variants.map(([name, g]) => [name, buildGlb(g)]));
  await mkdir(args.out, { recursive: true });

  const server = await startServer(glbs);
  const origin = `http://127.0.0.1:${server.address().port}`;
  let browser;
  const results = {};
  const problems = [];
  try {
    browser = await launch(chromium, { width: SIZE, height: SIZE });
    const { context } = browser;
    await keepInside(context, origin, (u) => problems.push(`request outside the test server: ${u}`));
    const page = await context.newPage();
    page.on('console', (m) => {
      if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
    });
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    await page.goto(`${origin}/`);
    await page.waitForFunction(() => window.kilnReady === true, null, { timeout: 30000 });
    for (const [name] of variants) {
      const r = await page.evaluate(([u, b, bands]) => window.kilnLight(u, b, bands),
        [`/glb/${name}.glb`, exp.bounds, { slope: SLOPE_BAND, x: X_BAND }]);
      const png = path.join(args.out, `normal-map-lighting-${name}.png`);
      await writeFile(png, Buffer.from(r.png.split(',')[1], 'base64'));
      r.rgba = Buffer.from(r.rgba, 'base64');
      results[name] = r;
      const m = r.meshes.map((x) => `${x.material}${x.normalMap ? ' normal map' : ''} ` +
        `normalScale [${x.normalScale}]${x.tangent ? ', TANGENT' : ', no TANGENT'}`).join('; ');
      console.log(`     ${name}: upper slope ${r.upper.mean.toFixed(1)}, lower slope ${r.lower.mean.toFixed(1)} ` +
        `(${r.upper.pixels}+${r.lower.pixels} pixels; ${m}) -> ${path.basename(png)}`);
    }
  } finally {
    await browser?.close();
    server.close();
  }

  let failures = 0;
  const check = (ok, what) => {
    if (!ok) failures++;
    console.log(`${ok ? 'ok  ' : 'fail'} ${what}`);
  };
  for (const p of problems) check(false, p);
  const t = results.tangents, n = results['no-tangents'], f = results['flipped-w'];
  check(t.meshes.length > 0 && t.meshes.every((x) => x.normalMap && x.tangent) &&
    n.meshes.every((x) => x.normalMap && !x.tangent),
    'the baked file loads with a normal map and TANGENT, the rewritten one without TANGENT');
  const contrast = (r) => r.upper.mean - r.lower.mean;
  check(contrast(t) >= MIN_SLOPE_CONTRAST,
    `with the baked tangents the upper slope is brighter than the lower by ${contrast(t).toFixed(1)} ` +
    `(need ${MIN_SLOPE_CONTRAST}; negative: the tangents' handedness is flipped)`);
  check(contrast(n) >= MIN_SLOPE_CONTRAST,
    `without tangents (three.js's frame from the UVs) the upper slope is brighter by ${contrast(n).toFixed(1)} ` +
    `(need ${MIN_SLOPE_CONTRAST}; negative: the normal map's green is flipped)`);
  const same = compare(t.rgba, n.rgba);
  check(same.meanAbs <= MAX_MEAN_ABS_DIFF && same.differingShare <= MAX_DIFFERING_SHARE,
    `the pictures with and without tangents agree: mean difference ${same.meanAbs.toFixed(2)} levels ` +
    `(at most ${MAX_MEAN_ABS_DIFF}), ${(same.differingShare * 100).toFixed(2)}% of pixels off by more than ` +
    `${PIXEL_DIFF_LEVELS} (at most ${MAX_DIFFERING_SHARE * 100}%)`);
  // The self-check: negated tangents must swap the slopes and break the
  // agreement, or the checks above could not have failed.
  check(Math.sign(contrast(f)) === -Math.sign(contrast(t)) && Math.abs(contrast(f)) >= MIN_SLOPE_CONTRAST,
    `self-check: with w negated the slopes swap (upper minus lower ${contrast(f).toFixed(1)})`);
  const apart = compare(t.rgba, f.rgba);
  check(apart.meanAbs > MAX_MEAN_ABS_DIFF && apart.differingShare > MAX_DIFFERING_SHARE,
    `self-check: the picture with w negated differs from the baked one: mean ${apart.meanAbs.toFixed(2)} levels, ` +
    `${(apart.differingShare * 100).toFixed(2)}% of pixels`);
  console.log(`normal-map-lighting: pictures in ${args.out}`);
  console.log(`normal-map-lighting: ${failures ? `${failures} check(s) failed` : 'every check passed'}`);
  process.exit(failures ? EXIT_FAILED : 0);
}

await main();
