#!/usr/bin/env node
// Renders kiln's glTF previews in headless Chromium with three.js, the way a
// person would look at them, and checks what a glance cannot: that each file
// loads without an error, draws something, and has the bounds the bake
// reported. Each plain .glb preview is also checked for how it looks:
//
// - lit sides: the side of its meshes a light hits is clearly brighter than
//   the same view lit from behind;
// - base colours: each opaque, lit material with a base colour texture shows,
//   under uniform white light alone, the mean colour of the factor times the
//   texture (decoded here from the file, sRGB to linear) and varies with the
//   texture, judged against the same meshes drawn in that flat colour;
// - variants: the pictures of an export (or scene) found in plain, Draco and
//   quantised form (told apart by their glTF extensions), and of the plain
//   .gltf beside its .glb, are the same as the plain .glb's.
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
import zlib from 'node:zlib';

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

const WIDTH = 320;
const HEIGHT = 240;
// A preview that covers less than this share of the picture is taken as blank.
const MIN_COVERAGE = 0.01;

// Lit sides: mean brightness (0..255 sRGB) by which the side a light hits
// must beat the same view lit from behind. Measured on the samples: most
// sides facing away are black (0..2) against 65..200 lit; the least margin,
// 31, is the demo's plinth, whose lava glows as brightly either way. Normals
// reversed make the margin negative.
const MIN_LIT_MARGIN = 15;

// Base colours: the surface's mean linear colour against the flat-coloured
// rendering of the same view, per channel, relative (to at least
// BASE_COLOR_FLOOR, so dark channels are judged in absolute terms). Only
// the texture differs between the two, so what moves the comparison is how
// evenly the two views show the texture: measured at most 5.3% (the
// programs' trees, overlapping sprites), 0.4% where all of it shows evenly
// (the wall). Measured on the samples with the texture taken off (the
// factor's white instead): 630..1480% off; black: 100%; sRGB read as linear:
// 160..240%; one texel: 15..71% (the spread below catches it every time).
const BASE_COLOR_TOLERANCE = 0.15;
const BASE_COLOR_FLOOR = 0.02;
// Below this many pixels a material is too small to judge.
const MIN_BASE_COLOR_PIXELS = 200;
// A texture sampled at one texel looks like a flat colour: the spread
// (standard deviation over mean of linear luminance) of the textured surface
// must exceed the flat-coloured one's by MIN_SPREAD_SHARE of the texture's
// own spread, when the texture varies at all (MIN_TEXTURE_SPREAD).
// Mip-mapping lowers the spread where the texture is seen small: the least
// gain measured is 0.057 of 0.244 (the programs' grass of small sprites);
// one texel gives next to none (-0.004..+0.010 measured).
const MIN_TEXTURE_SPREAD = 0.05;
const MIN_SPREAD_SHARE = 0.1;

// Variants: share of the drawn pixels (either picture not background) that
// may differ by more than VARIANT_PIXEL_LEVELS in a channel. Draco's 14-bit
// positions and 10-bit normals, and quantisation, shift shading by a few
// levels and silhouettes by a pixel here and there: measured at most 0.14% of
// the drawn pixels, except where coplanar sprites overlap and the depth
// test picks another of them (the programs' trees, 1.4% with Draco). Wrong
// geometry, normals or UVs change much more: with the compressed forms'
// normals swizzled, the pictures that failed differed on 6..100% of their
// pixels; with their UVs halved, 4..48%.
const VARIANT_PIXEL_LEVELS = 24;
const MAX_VARIANT_DIFFERING_SHARE = 0.03;

function usage() {
  return [
    'usage: node render-gltf.mjs (--report REPORT.json | --reports-dir DIR)... --out PNG_DIR',
    '',
    'Renders each glTF preview a kiln bake report lists (exports with bounds,',
    'project scenes) in headless Chromium and checks it loads, is not blank,',
    'matches the reported bounds, is lit on the side facing the light, shows',
    'its base colour textures, and looks the same plain, Draco and quantised.',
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
      targets.push({
        file: resolveOutput(f.path, reportPath),
        bounds: e.bounds,
        what: `export ${e.name}`,
        key: `${e.project ?? '?'}/${e.name}`,
      });
    }
  }
  for (const p of report.projects ?? []) {
    if (!p.scene?.bounds) continue;
    targets.push({
      file: resolveOutput(p.scene.path, reportPath),
      bounds: p.scene.bounds,
      what: `scene of ${p.name ?? p.project ?? '?'}`,
      key: `${p.name ?? p.project ?? '?'} (scene)`,
    });
  }
  return targets;
}

// --- Base colour textures, read from the file by the test itself rather
// than through the browser, so that an image the page decodes wrongly (or
// not at all) cannot also set the expectation.

// Decodes a non-interlaced PNG of 8 or 16 bits per channel (grey, grey and
// alpha, RGB, RGBA, or a palette) into RGBA bytes: what kiln writes and more.
function decodePng(buf) {
  const sig = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  if (buf.length < 8 || !buf.subarray(0, 8).equals(sig)) throw new Error('not a PNG image');
  let ihdr = null;
  let palette = null;
  let trns = null;
  const idat = [];
  for (let at = 8; at + 12 <= buf.length;) {
    const len = buf.readUInt32BE(at);
    const type = buf.toString('latin1', at + 4, at + 8);
    const data = buf.subarray(at + 8, at + 8 + len);
    if (type === 'IHDR') ihdr = data;
    else if (type === 'PLTE') palette = data;
    else if (type === 'tRNS') trns = data;
    else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
    at += 12 + len;
  }
  if (!ihdr) throw new Error('PNG without IHDR');
  const width = ihdr.readUInt32BE(0), height = ihdr.readUInt32BE(4);
  const depth = ihdr[8], colorType = ihdr[9], interlace = ihdr[12];
  const channels = { 0: 1, 2: 3, 3: 1, 4: 2, 6: 4 }[colorType];
  if (!channels || interlace !== 0 || !(depth === 8 || depth === 16 || (colorType === 3 && depth <= 8))) {
    throw new Error(`PNG of colour type ${colorType}, ${depth} bits${interlace ? ', interlaced' : ''} is not supported`);
  }
  const bitsPerPixel = channels * depth;
  const bpp = Math.max(1, bitsPerPixel >> 3);
  const stride = Math.ceil((width * bitsPerPixel) / 8);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  if (raw.length < height * (stride + 1)) throw new Error('PNG image data is short');
  const rows = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const row = rows.subarray(y * stride, (y + 1) * stride);
    const up = y ? rows.subarray((y - 1) * stride, y * stride) : null;
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? row[x - bpp] : 0;
      const b = up ? up[x] : 0;
      const c = up && x >= bpp ? up[x - bpp] : 0;
      let v = src[x];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      } else if (filter !== 0) throw new Error(`PNG row filter ${filter} is not valid`);
      row[x] = v & 0xff;
    }
  }
  const out = Buffer.alloc(width * height * 4);
  const sample = (y, i) => {
    if (depth === 16) return rows[y * stride + i * 2];
    if (depth === 8) return rows[y * stride + i];
    const bit = i * depth;
    return (rows[y * stride + (bit >> 3)] >> (8 - depth - (bit & 7))) & ((1 << depth) - 1);
  };
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const o = (y * width + x) * 4;
      const s = (k) => sample(y, x * channels + k);
      if (colorType === 3) {
        const i = s(0);
        for (let k = 0; k < 3; k++) out[o + k] = palette?.[i * 3 + k] ?? 0;
        out[o + 3] = trns && i < trns.length ? trns[i] : 255;
      } else if (channels <= 2) {
        out[o] = out[o + 1] = out[o + 2] = s(0);
        out[o + 3] = channels === 2 ? s(1) : 255;
      } else {
        for (let k = 0; k < 3; k++) out[o + k] = s(k);
        out[o + 3] = channels === 4 ? s(3) : 255;
      }
    }
  }
  return { width, height, rgba: out };
}

const SRGB_TO_LINEAR = Float64Array.from({ length: 256 }, (_, i) => {
  const c = i / 255;
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
});

// Mean linear RGB of a base colour texture (sRGB-encoded, as glTF says) and
// the spread of its linear luminance (standard deviation over mean).
function textureStats({ rgba }) {
  const sum = [0, 0, 0];
  let lum = 0, lum2 = 0;
  const n = rgba.length / 4;
  for (let i = 0; i < rgba.length; i += 4) {
    const c = [SRGB_TO_LINEAR[rgba[i]], SRGB_TO_LINEAR[rgba[i + 1]], SRGB_TO_LINEAR[rgba[i + 2]]];
    for (let k = 0; k < 3; k++) sum[k] += c[k];
    const l = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    lum += l;
    lum2 += l * l;
  }
  const mean = lum / n;
  return { mean: sum.map((v) => v / n), spread: mean > 0 ? Math.sqrt(Math.max(lum2 / n - mean * mean, 0)) / mean : 0 };
}

function parseGltfFile(bytes, file) {
  if (/\.gltf$/i.test(file)) return { json: JSON.parse(bytes.toString('utf8')), bin: null };
  let json = null;
  let bin = null;
  for (let at = 12; at + 8 <= bytes.length;) {
    const len = bytes.readUInt32LE(at);
    const type = bytes.readUInt32LE(at + 4);
    if (type === 0x4e4f534a) json = JSON.parse(bytes.toString('utf8', at + 8, at + 8 + len));
    else if (type === 0x004e4942) bin = bytes.subarray(at + 8, at + 8 + len);
    at += 8 + len;
  }
  if (!json) throw new Error('GLB without a JSON chunk');
  return { json, bin };
}

async function imageBytes(doc, image, file) {
  if (image.bufferView !== undefined) {
    const v = doc.json.bufferViews[image.bufferView];
    const buffer = doc.json.buffers?.[v.buffer];
    let data = doc.bin;
    if (buffer?.uri !== undefined) data = await uriBytes(buffer.uri, file);
    if (!data) throw new Error(`buffer ${v.buffer} has no data`);
    return data.subarray(v.byteOffset ?? 0, (v.byteOffset ?? 0) + v.byteLength);
  }
  return uriBytes(image.uri, file);
}

async function uriBytes(uri, file) {
  const m = /^data:[^,]*;base64,(.*)$/s.exec(uri);
  if (m) return Buffer.from(m[1], 'base64');
  return readFile(path.join(path.dirname(file), decodeURIComponent(uri)));
}

// The preview form (variantOf) and, by glTF material index, statistics of
// every base colour texture.
async function readPreview(file) {
  const doc = parseGltfFile(await readFile(file), file);
  const found = {};
  for (const [i, m] of (doc.json.materials ?? []).entries()) {
    const t = m.pbrMetallicRoughness?.baseColorTexture;
    if (!t) continue;
    const image = doc.json.images?.[doc.json.textures?.[t.index]?.source];
    if (!image) throw new Error(`material ${m.name ?? i}: base colour texture ${t.index} has no image`);
    found[i] = textureStats(decodePng(await imageBytes(doc, image, file)));
  }
  return { variant: variantOf(doc.json.extensionsUsed ?? []), textures: found };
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

// Runs in the page: window.kilnRender(url, bounds, probe) loads one file,
// renders it and describes it.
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

// Decodes the sRGB bytes the canvas holds (outputColorSpace is sRGB) to linear.
const LINEAR = Float64Array.from({ length: 256 }, (_, i) => {
  const c = i / 255;
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
});

function materialOf(o) {
  return Array.isArray(o.material) ? o.material[0] : o.material;
}

// Which object each pixel shows: every mesh drawn flat in its id (1..255; 0
// is the background) as linear red, so that the byte read back is the id.
// The id materials are kept for the page's life: they share one shader,
// compiled once rather than per file.
const idMaterials = new Map();
function idMaterial(id, side) {
  const key = id * 4 + side;
  if (!idMaterials.has(key)) {
    const mat = new THREE.MeshBasicMaterial({ side });
    mat.color.setRGB(id / 255, 0, 0, THREE.LinearSRGBColorSpace);
    idMaterials.set(key, mat);
  }
  return idMaterials.get(key);
}

function idPass(scene, camera, meshes, idOf) {
  const saved = meshes.map((m) => m.material);
  meshes.forEach((m) => (m.material = idMaterial(idOf(m), materialOf(m).side)));
  const space = renderer.outputColorSpace;
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.render(scene, camera);
  renderer.outputColorSpace = space;
  meshes.forEach((m, i) => (m.material = saved[i]));
  const px = pixels();
  const ids = new Uint8Array(W * H);
  for (let i = 0; i < ids.length; i++) ids[i] = px[i * 4];
  return ids;
}

// The appearance probes render the meshes alone (no lines or points) against
// black, from the main render's camera, under the main render's two lights
// set up anew: the same kinds and number of lights (only their colours,
// intensities and places change), so that three.js reuses the shaders it
// compiled for the main render rather than compiling each material again.
function probeScene(model) {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x000000);
  const sky = new THREE.HemisphereLight(0xffffff, 0xffffff, 0);
  const sun = new THREE.DirectionalLight(0xffffff, 0);
  scene.add(sky, sun, sun.target, model);
  const meshes = [];
  model.traverse((o) => {
    if (o.isMesh) meshes.push(o);
    else if (o.isLine || o.isPoints) o.visible = false;
  });
  return { scene, sky, sun, meshes };
}

// The side of the model the light hits is brighter than the side facing
// away from it: the same view, lit only by a sun behind the camera, then only
// by a sun behind the model. Mean sRGB brightness (0..255) over the meshes.
function litSides(probe, camera, center, dist) {
  const { scene, sky, sun, meshes } = probe;
  const ids = idPass(scene, camera, meshes, () => 1);
  sky.intensity = 0;
  sun.intensity = 3;
  sun.target.position.copy(center);
  const toward = camera.position.clone().sub(center).normalize().multiplyScalar(dist);
  const mean = (sign) => {
    sun.position.copy(center).addScaledVector(toward, sign);
    renderer.render(scene, camera);
    const px = pixels();
    let sum = 0, n = 0;
    for (let i = 0; i < ids.length; i++) {
      if (!ids[i]) continue;
      sum += (px[i * 4] + px[i * 4 + 1] + px[i * 4 + 2]) / 3;
      n++;
    }
    return n ? sum / n : NaN;
  };
  return { pixels: ids.reduce((n, v) => n + (v ? 1 : 0), 0), lit: mean(1), away: mean(-1) };
}

// The base colour as drawn: each opaque, lit, textured material's surface
// under uniform white light alone (a hemisphere light of one colour, the same
// irradiance from every side, so the same shading whatever the normal),
// against the same meshes with that material's texture replaced by one texel
// of its mean colour (baseColors: glTF material index -> linear RGB mean of
// its base colour texture, decoded by the test itself). Both with the
// emissive and occlusion terms off, which would otherwise add to or scale the
// base colour (as uniforms, so that the shaders stay). Seen from the main
// view and from the opposite side, so that most of a closed surface counts.
function baseColorProbe(probe, camera, center, baseColors) {
  const { scene, sky, sun, meshes } = probe;
  const index = (m) => parser.associations.get(materialOf(m))?.materials;
  const probed = [];
  for (const m of meshes) {
    const mat = materialOf(m);
    const i = index(m);
    // Whether three.js put the texture on (mat.map) is not asked: a missing
    // one shows as the factor's colour, far off the texture's mean.
    if (!mat.isMeshStandardMaterial || mat.transparent || mat.alphaTest > 0) continue;
    if (baseColors[i] === undefined || probed.includes(i) || probed.length >= 254) continue;
    probed.push(i);
  }
  if (probed.length === 0) return [];
  const idOf = (m) => {
    const k = probed.indexOf(index(m));
    return k < 0 ? 255 : k + 1;
  };
  const seen = new Set();
  for (const m of meshes) {
    for (const mat of [m.material].flat()) {
      if (seen.has(mat)) continue;
      seen.add(mat);
      mat.emissive?.setRGB(0, 0, 0);
      if ('aoMapIntensity' in mat) mat.aoMapIntensity = 0;
    }
  }
  // One texel of each mean, in half floats (linear, filterable everywhere)
  // rather than 8-bit sRGB, whose rounding would move dark means by percents.
  const swaps = [];
  for (const m of meshes) {
    const mat = materialOf(m);
    if (idOf(m) === 255 || swaps.some((s) => s.mat === mat)) continue;
    const [r, g, b] = baseColors[index(m)];
    const half = THREE.DataUtils.toHalfFloat;
    const texel = new THREE.DataTexture(new Uint16Array([half(r), half(g), half(b), half(1)]), 1, 1,
      THREE.RGBAFormat, THREE.HalfFloatType);
    texel.colorSpace = THREE.LinearSRGBColorSpace;
    texel.needsUpdate = true;
    swaps.push({ mat, map: mat.map, texel });
  }
  sky.color.set(0xffffff);
  sky.groundColor.set(0xffffff);
  sky.intensity = 1;
  sun.intensity = 0;
  const zero = () => ({ n: 0, rgb: [0, 0, 0], lum: 0, lum2: 0 });
  const stats = probed.map(() => ({ drawn: zero(), flat: zero() }));
  const accumulate = (ids, key) => {
    const px = pixels();
    for (let p = 0; p < ids.length; p++) {
      const k = ids[p] - 1;
      if (k < 0 || k >= probed.length) continue;
      const s = stats[k][key];
      const c = [LINEAR[px[p * 4]], LINEAR[px[p * 4 + 1]], LINEAR[px[p * 4 + 2]]];
      const l = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
      s.n++;
      for (let j = 0; j < 3; j++) s.rgb[j] += c[j];
      s.lum += l;
      s.lum2 += l * l;
    }
  };
  // A material three.js left without a map needs a shader with one.
  const swap = (to) => swaps.forEach((s) => {
    s.mat.map = s[to];
    if (!s.map) s.mat.needsUpdate = true;
  });
  const offset = camera.position.clone().sub(center);
  for (const side of [1, -1]) {
    const view = camera.clone();
    view.position.copy(center).addScaledVector(offset, side);
    view.lookAt(center);
    const ids = idPass(scene, view, meshes, idOf);
    renderer.render(scene, view);
    accumulate(ids, 'drawn');
    swap('texel');
    renderer.render(scene, view);
    accumulate(ids, 'flat');
    swap('map');
  }
  for (const s of swaps) s.texel.dispose();
  const summary = (s) => {
    const mean = s.lum / Math.max(s.n, 1);
    const sd = Math.sqrt(Math.max(s.lum2 / Math.max(s.n, 1) - mean * mean, 0));
    return { rgb: s.rgb.map((v) => v / Math.max(s.n, 1)), spread: mean > 0 ? sd / mean : 0 };
  };
  return probed.map((i, k) => ({
    material: i,
    name: parser.json.materials?.[i]?.name ?? String(i),
    pixels: stats[k].drawn.n,
    drawn: summary(stats[k].drawn),
    flat: summary(stats[k].flat),
  }));
}

let parser = null;

// Loads one file, renders it and describes it. bounds (the report's) frame
// the camera, so that every variant of an export is seen from the same
// place. With probe ({ baseColors } as for baseColorProbe), the appearance
// probes run too.
window.kilnRender = async (url, bounds, probe) => {
  const gltf = await loader.loadAsync(url);
  parser = gltf.parser;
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
  const frame = bounds ? new THREE.Box3(new THREE.Vector3(...bounds.min), new THREE.Vector3(...bounds.max)) : box;

  let center = null, dist = 0;
  if (!frame.isEmpty()) {
    center = frame.getCenter(new THREE.Vector3());
    const radius = Math.max(frame.getSize(new THREE.Vector3()).length() / 2, 1e-6);
    dist = radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.1;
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
    background: Array.from(empty.subarray(0, 3)),
    png: canvas.toDataURL('image/png'),
  };
  if (center && probe) {
    const p = probeScene(model);
    if (p.meshes.length) {
      result.sides = litSides(p, camera, center, dist);
      result.baseColors = baseColorProbe(p, camera, center, probe.baseColors);
    }
  }
  model.traverse((o) => {
    o.geometry?.dispose();
    for (const m of [o.material ?? []].flat()) {
      for (const v of Object.values(m)) if (v?.isTexture) v.dispose();
      m.dispose();
    }
  });
  parser = null;
  return result;
};
window.kilnReady = true;
`;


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
      if (!root || !plainParts(rest)) {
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
  return listenOnLoopback(server);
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

function fmtRgb(v) {
  return `(${v.map((x) => x.toFixed(3)).join(', ')})`;
}

// The side of the model a light hits must be clearly brighter than the same
// view lit from behind the model.
function checkSides(sides) {
  if (!sides || !sides.pixels) return { summary: '' };
  const margin = sides.lit - sides.away;
  const summary = `, lit side ${sides.lit.toFixed(1)} vs away ${sides.away.toFixed(1)}`;
  if (margin >= MIN_LIT_MARGIN) return { summary };
  return {
    summary,
    problem: `the side facing the light is not brighter than the side facing away: mean ${sides.lit.toFixed(1)} ` +
      `against ${sides.away.toFixed(1)} (need ${MIN_LIT_MARGIN} more; normals reversed or lighting broken?)`,
  };
}

// Each textured material's surface must show the base colour factor times
// its texture's mean, as the same surface does in that flat colour, and vary
// about as much as the texture does.
function checkBaseColors(probes, textures) {
  const problems = [];
  const parts = [];
  for (const p of probes) {
    const tex = textures[p.material];
    if (!tex) continue;
    if (p.pixels < MIN_BASE_COLOR_PIXELS) {
      parts.push(`${p.name} too small to judge (${p.pixels} pixels)`);
      continue;
    }
    const off = p.drawn.rgb.map((v, k) => Math.abs(v - p.flat.rgb[k]) / Math.max(p.flat.rgb[k], BASE_COLOR_FLOOR));
    const worst = Math.max(...off);
    const gain = p.drawn.spread - p.flat.spread;
    parts.push(`${p.name} ${fmtRgb(p.drawn.rgb)} vs ${fmtRgb(p.flat.rgb)} (${(worst * 100).toFixed(1)}% off), ` +
      `spread ${p.drawn.spread.toFixed(3)} vs flat ${p.flat.spread.toFixed(3)}, texture ${tex.spread.toFixed(3)}`);
    if (!(worst <= BASE_COLOR_TOLERANCE)) {
      problems.push(`material ${p.name}: the surface's mean colour ${fmtRgb(p.drawn.rgb)} (linear) is ` +
        `${(worst * 100).toFixed(1)}% off the base colour factor times the texture's mean, ${fmtRgb(p.flat.rgb)} ` +
        `as drawn in that flat colour (at most ${BASE_COLOR_TOLERANCE * 100}%; texture missing, black or in the wrong colour space?)`);
    }
    if (tex.spread >= MIN_TEXTURE_SPREAD && !(gain >= MIN_SPREAD_SHARE * tex.spread)) {
      problems.push(`material ${p.name}: the surface varies no more with its texture than in one flat colour ` +
        `(spread ${p.drawn.spread.toFixed(3)} against ${p.flat.spread.toFixed(3)}; the texture's is ` +
        `${tex.spread.toFixed(3)}, need ${MIN_SPREAD_SHARE} of that more): the texture is sampled at one texel ` +
        `(no UVs, or all alike?)`);
    }
  }
  return { problems, summary: parts.length ? `, base colour: ${parts.join('; ')}` : '' };
}

// The preview forms kiln writes, told apart by the extensions they use.
function variantOf(extensions) {
  const draco = extensions.includes('KHR_draco_mesh_compression');
  const quantized = extensions.includes('KHR_mesh_quantization');
  if (draco && quantized) return 'draco+quantized';
  return draco ? 'draco' : quantized ? 'quantized' : 'plain';
}

// Share of the pixels either picture draws (not the background) on which
// the two differ by more than VARIANT_PIXEL_LEVELS in some channel.
function pictureDifference(a, b, background) {
  let drawn = 0;
  let differing = 0;
  for (let i = 0; i < a.length; i += 4) {
    let worst = 0;
    let model = false;
    for (let c = 0; c < 3; c++) {
      worst = Math.max(worst, Math.abs(a[i + c] - b[i + c]));
      if (Math.abs(a[i + c] - background[c]) > 2 || Math.abs(b[i + c] - background[c]) > 2) model = true;
    }
    if (model) drawn++;
    if (worst > VARIANT_PIXEL_LEVELS) differing++;
  }
  return { drawn, share: drawn ? differing / drawn : 0 };
}

// Every export (and scene) must look the same in each form it was baked
// in: each picture against that of the plain .glb of the same export, same
// project and same reported bounds (the variants' bounds are the same, taken
// before quantisation). The reference is the .glb beside a .gltf if there is
// one (a Draco bake's line-only files are plain too). Returns the number of
// failures.
function compareVariants(pictures) {
  const groups = new Map();
  for (const p of pictures) {
    const key = `${p.target.key} ${JSON.stringify(p.target.bounds)}`;
    if (!groups.has(key)) groups.set(key, []);
    groups.get(key).push(p);
  }
  let failures = 0;
  let compared = 0;
  for (const group of groups.values()) {
    const plainGlbs = group.filter((p) => p.variant === 'plain' && /\.glb$/i.test(p.target.file));
    const besideGltf = (p) => group.some((q) => q.target.file === p.target.file.replace(/\.glb$/i, '.gltf'));
    const ref = plainGlbs.find(besideGltf) ?? plainGlbs[0];
    if (!ref) continue;
    for (const p of group) {
      if (p === ref) continue;
      compared++;
      const d = pictureDifference(ref.rgba, p.rgba, ref.background);
      const what = `${p.target.key} (${p.variant}): ${p.png} against ${ref.png}: ${(d.share * 100).toFixed(2)}% of ` +
        `the ${d.drawn} pixels drawn differ by more than ${VARIANT_PIXEL_LEVELS} levels ` +
        `(at most ${MAX_VARIANT_DIFFERING_SHARE * 100}%)`;
      if (d.share <= MAX_VARIANT_DIFFERING_SHARE) {
        console.log(`ok   same picture ${what}`);
      } else {
        failures++;
        console.log(`fail same picture ${what}`);
      }
    }
  }
  console.log(`render-gltf: ${compared} pictures compared with the plain .glb of the same export, ` +
    `${compared - failures} the same, ${failures} different`);
  return failures;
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
  let different = 0;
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
    const pictures = [];
    for (const [n, t] of targets.entries()) {
      problems = [];
      const before = outside.length;
      let result = null;
      let preview = null;
      try {
        if (!existsSync(t.file)) throw new Error('file not found');
        preview = await readPreview(t.file).catch((err) => {
          throw new Error(`reading its base colour textures: ${err.message}`);
        });
        page ??= await openPage();
        const url = `/files/${dirs.indexOf(path.dirname(t.file))}/${encodeURIComponent(path.basename(t.file))}`;
        // The appearance probes run on the plain .glb files only: the other
        // forms must look the same (compareVariants), and hold the same
        // materials and images.
        const probe = preview.variant === 'plain' && /\.glb$/i.test(t.file) &&
          { baseColors: Object.fromEntries(Object.entries(preview.textures).map(([i, x]) => [i, x.mean])) };
        result = await page.evaluate(([u, b, p]) => window.kilnRender(u, b, p), [url, t.bounds, probe]);
      } catch (err) {
        problems.push(`load failed: ${err.message.split('\n')[0]}`);
      }
      for (const u of outside.slice(before)) problems.push(`request outside the test server: ${u}`);
      let summary = '';
      if (result) {
        const png = names[n];
        const pngBytes = Buffer.from(result.png.split(',')[1], 'base64');
        await writeFile(path.join(args.out, png), pngBytes);
        const b = checkBounds(result.box, t.bounds);
        if (b) problems.push(b);
        if (result.coverage < MIN_COVERAGE) {
          problems.push(`blank picture: ${(result.coverage * 100).toFixed(2)}% of pixels drawn (need ${MIN_COVERAGE * 100}%)`);
        }
        const lit = checkSides(result.sides);
        if (lit.problem) problems.push(lit.problem);
        const colours = checkBaseColors(result.baseColors ?? [], preview.textures);
        problems.push(...colours.problems);
        summary = `${result.triangles} triangles, ${result.lines} lines, ${(result.coverage * 100).toFixed(1)}% drawn` +
          `${lit.summary}${colours.summary} -> ${png}`;
        // The PNG holds the canvas's pixels losslessly: cheaper to decode
        // here than to pass them out of the page a second time.
        pictures.push({
          target: t, png, variant: preview.variant, background: result.background,
          rgba: decodePng(pngBytes).rgba,
        });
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
    different = compareVariants(pictures);
  } finally {
    await browser?.close();
    server.close();
  }
  const passed = targets.length - failures;
  console.log(`render-gltf: pictures in ${args.out}`);
  console.log(`render-gltf: ${passed} passed, ${failures} failed` +
    `${different ? `; ${different} variant picture(s) differ` : ''}`);
  process.exit(failures || different ? EXIT_FAILED : 0);
}

await main();
