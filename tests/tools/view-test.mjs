#!/usr/bin/env node
// Tests `kiln view` end to end: starts it on folders of previews, checks its
// API and that it keeps requests inside the folder and itself on 127.0.0.1,
// then drives the page in headless Chromium (open a preview, counts, the
// wireframe and material toggles) and stops it with SIGTERM.
//
//   node tests/tools/view-test.mjs --kiln build/kiln --dir PREVIEWS [--dir ...] --out PNG_DIR
//
// Each folder needs at least one .glb or .gltf file; the page's screenshots
// go to PNG_DIR as artefacts.
//
// Exit status: 0 when every check passes, 1 when one fails, 2 on bad usage,
//              3 when playwright-core, three or /usr/bin/chromium is missing.

import { spawn } from 'node:child_process';
import { existsSync, readFileSync, readdirSync, statSync } from 'node:fs';
import { mkdir } from 'node:fs/promises';
import http from 'node:http';
import net from 'node:net';
import path from 'node:path';

import { keepInside, launch, requireBrowser } from './browser.mjs';

const EXIT_FAILED = 1;
const EXIT_USAGE = 2;

function usage() {
  return 'usage: node view-test.mjs --kiln KILN --dir PREVIEWS [--dir PREVIEWS...] --out PNG_DIR';
}

function parseArgs(argv) {
  const a = { kiln: null, dirs: [], out: null };
  for (let i = 0; i < argv.length; i += 2) {
    const [k, v] = [argv[i], argv[i + 1]];
    if (v === undefined) return null;
    if (k === '--kiln') a.kiln = v;
    else if (k === '--dir') a.dirs.push(v);
    else if (k === '--out') a.out = v;
    else return null;
  }
  return a.kiln && a.out && a.dirs.length ? a : null;
}

let passed = 0;
let failed = 0;
function check(ok, what, detail = '') {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? 'ok  ' : 'fail'} ${what}${!ok && detail ? `: ${detail}` : ''}`);
  return ok;
}

// The glTF JSON of a .glb or .gltf file.
function gltfJson(file) {
  const b = readFileSync(file);
  if (b.length >= 20 && b.readUInt32LE(0) === 0x46546c67) {
    return JSON.parse(b.subarray(20, 20 + b.readUInt32LE(12)).toString('utf8'));
  }
  return JSON.parse(b.toString('utf8'));
}

// What the file holds, from its accessors, independently of the page.
function fileCounts(json) {
  let triangles = 0;
  let lines = 0;
  let vertices = 0;
  const materials = new Set();
  for (const mesh of json.meshes ?? []) {
    for (const p of mesh.primitives) {
      const n = json.accessors[p.indices ?? p.attributes.POSITION].count;
      if ((p.mode ?? 4) === 4) triangles += n / 3;
      if (p.mode === 1) lines += n / 2;
      vertices += json.accessors[p.attributes.POSITION].count;
      materials.add(p.material ?? 'default');
    }
  }
  return { triangles, lines, vertices, materials: materials.size };
}

function previewsIn(dir) {
  return readdirSync(dir, { withFileTypes: true })
    .filter((e) => e.isFile() && /\.(glb|gltf)$/i.test(e.name) && !e.name.startsWith('.'))
    .map((e) => ({ name: e.name, bytes: statSync(path.join(dir, e.name)).size }))
    .sort((a, b) => (a.name < b.name ? -1 : a.name > b.name ? 1 : 0));
}

// Starts `kiln view DIR` with the given extra arguments; resolves with the
// child and the URL it printed, or rejects with its stderr when it exits.
function startKiln(kiln, dir, extra = []) {
  const child = spawn(kiln, ['view', dir, ...extra], { stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '';
  let err = '';
  child.stderr.on('data', (d) => (err += d));
  const exited = new Promise((resolve) => child.once('exit', (code, signal) => resolve({ code, signal, err: () => err })));
  const started = new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no URL on stdout after 30 s; stderr: ${err}`)), 30000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/^kiln view: (http:\/\/127\.0\.0\.1:(\d+)\/) \((\d+) previews? in (.*)\)\n/);
      if (m) {
        clearTimeout(timer);
        resolve({ url: m[1], port: Number(m[2]), count: Number(m[3]) });
      }
    });
    exited.then((e) => {
      clearTimeout(timer);
      reject(new Error(`kiln view exited (${e.code ?? e.signal}) before serving: ${err.trim()}`));
    });
  });
  // A caller that only waits for the exit must not leave this unhandled.
  started.catch(() => {});
  return { child, started, exited };
}

// A raw GET, so that the path reaches the server exactly as written.
function rawGet(port, p) {
  return new Promise((resolve, reject) => {
    const req = http.get({ host: '127.0.0.1', port, path: p }, (res) => {
      const chunks = [];
      res.on('data', (c) => chunks.push(c));
      res.on('end', () => resolve({ status: res.statusCode, type: res.headers['content-type'], body: Buffer.concat(chunks) }));
    });
    req.on('error', reject);
  });
}

function connects(host, port) {
  return new Promise((resolve) => {
    const s = net.connect({ host, port });
    s.once('connect', () => (s.destroy(), resolve(true)));
    s.once('error', () => resolve(false));
  });
}

// Local addresses of the listening TCP sockets on `port`, from /proc.
function listeners(port) {
  const found = [];
  for (const f of ['/proc/net/tcp', '/proc/net/tcp6']) {
    if (!existsSync(f)) continue;
    for (const line of readFileSync(f, 'utf8').split('\n').slice(1)) {
      const cols = line.trim().split(/\s+/);
      if (cols.length < 4 || cols[3] !== '0A') continue;
      const [addr, hexPort] = cols[1].split(':');
      if (parseInt(hexPort, 16) === port) found.push(`${path.basename(f)}:${addr}`);
    }
  }
  return found;
}

async function checkServer(dir, port, count) {
  const want = previewsIn(dir);
  check(count === want.length, `${dir}: startup line counts ${want.length} previews`, `said ${count}`);
  const api = await rawGet(port, '/api/previews');
  const list = api.status === 200 ? JSON.parse(api.body) : null;
  const same = list && list.length === want.length && list.every((p, i) => p.name === want[i].name && p.bytes === want[i].bytes);
  check(api.type === 'application/json' && same,
    `${dir}: /api/previews lists the folder's .glb and .gltf files, sorted`,
    `got ${api.status} ${api.type} ${api.body.toString().slice(0, 200)}`);

  const first = want[0];
  const file = await rawGet(port, `/files/${encodeURIComponent(first.name)}`);
  const type = first.name.endsWith('.glb') ? 'model/gltf-binary' : 'model/gltf+json';
  check(file.status === 200 && file.type === type && file.body.equals(readFileSync(path.join(dir, first.name))),
    `${dir}: /files/${first.name} is the file, as ${type}`, `${file.status} ${file.type}`);
  const types = [
    ['/', 'text/html'],
    ['/viewer/viewer.js', 'text/javascript'],
    ['/viewer/viewer.css', 'text/css'],
    ['/three/build/three.module.js', 'text/javascript'],
    ['/three/examples/jsm/libs/draco/draco_decoder.wasm', 'application/wasm'],
  ];
  for (const [p, t] of types) {
    const r = await rawGet(port, p);
    check(r.status === 200 && r.type?.split(';')[0] === t, `${dir}: ${p} is ${t}`, `${r.status} ${r.type}`);
  }

  // Each names a real file outside the folder (or a hidden one) some way.
  const self = encodeURIComponent(path.basename(dir));
  const outside = [
    '/files/..%2FCMakeLists.txt',
    `/files/..%2F${self}%2F${encodeURIComponent(first.name)}`,
    `/files/%2e%2e%2f${self}%2f${encodeURIComponent(first.name)}`,
    `/files/..%5C${self}%5C${encodeURIComponent(first.name)}`,
    `/files/../${self}/${encodeURIComponent(first.name)}`,
    '/files/%2Fetc%2Fpasswd',
    '/files/.',
    '/files/..',
    '/three/..%2F..%2Fpackage.json',
    '/three/../../package.json',
    '/three/build/..%2Fpackage.json',
    '/viewer/..%2Fmain.cpp',
    '/viewer/package.json',
    '/viewer/node_modules%2Fthree%2Fpackage.json',
  ];
  for (const p of outside) {
    const r = await rawGet(port, p);
    check(r.status === 404, `${dir}: ${p} is 404`, `got ${r.status}`);
  }

  const where = listeners(port);
  check(where.length === 1 && where[0] === 'tcp:0100007F', `${dir}: listens on 127.0.0.1:${port} only`,
    `listening sockets: ${where.join(', ') || 'none'}`);
  check(!(await connects('127.0.0.2', port)), `${dir}: does not answer on 127.0.0.2`);
  return want;
}

async function checkPage(context, url, dir, want, outDir) {
  const origin = new URL(url).origin;
  const problems = [];
  const page = await context.newPage();
  page.on('console', (m) => m.type() === 'error' && problems.push(`console error: ${m.text()}`));
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  await keepInside(page, origin, (u) => problems.push(`request outside kiln view: ${u}`));
  // Fixture folders are <variant>/<project>: both name a screenshot.
  const label = `${path.basename(path.dirname(path.resolve(dir)))}-${path.basename(dir)}`;
  try {
    await page.goto(url);
    await page.waitForFunction((n) => document.querySelectorAll('#previews button').length === n, want.length, { timeout: 30000 });
    const names = await page.$$eval('#previews button', (bs) => bs.map((b) => b.dataset.name));
    check(JSON.stringify(names) === JSON.stringify(want.map((p) => p.name)), `${label}: the page lists every preview`, names.join(', '));

    // The preview with the most materials, so that hiding one leaves others.
    const pick = want
      .map((p) => ({ ...p, counts: fileCounts(gltfJson(path.join(dir, p.name))) }))
      .filter((p) => p.counts.triangles > 0)
      .sort((a, b) => b.counts.materials - a.counts.materials)[0];
    if (!check(pick !== undefined, `${label}: a preview with triangles to open`)) return;
    await page.click(`#previews button[data-name="${pick.name}"]`);
    await page.waitForFunction(() => ['loaded', 'error'].includes(document.body.dataset.state), null, { timeout: 60000 });
    const state = await page.evaluate(() => document.body.dataset.state);
    if (!check(state === 'loaded', `${label}: ${pick.name} loads`, await page.textContent('#error'))) return;

    const shown = await page.evaluate(() => ({
      triangles: Number(document.getElementById('triangles').textContent),
      vertices: Number(document.getElementById('vertices').textContent),
      lines: Number(document.getElementById('lines').textContent),
      linesShown: !document.getElementById('lines').hidden,
    }));
    const c = pick.counts;
    check(shown.triangles === c.triangles && shown.vertices === c.vertices && shown.lines === c.lines &&
      shown.linesShown === c.lines > 0,
      `${label}: ${pick.name} counts ${c.triangles} triangles, ${c.vertices} vertices, ${c.lines} lines`,
      `page shows ${JSON.stringify(shown)}`);

    const canvas = page.locator('#view canvas');
    const shot = () => canvas.screenshot();
    const base = await shot();
    await page.screenshot({ path: path.join(outDir, `${label}-${pick.name}.png`) });
    const before = await page.evaluate(() => window.kilnView.state());

    await page.click('#wireframe');
    const wire = await page.evaluate(() => ({ s: window.kilnView.state(), d: document.body.dataset.wireframe }));
    const wireShot = await shot();
    check(before.wireframeMeshes === 0 && wire.d === 'on' && wire.s.meshes > 0 && wire.s.wireframeMeshes === wire.s.meshes &&
      !wireShot.equals(base), `${label}: wireframe turns every mesh to wireframe and changes the picture`,
      JSON.stringify({ before: before.wireframeMeshes, after: wire }));
    await page.screenshot({ path: path.join(outDir, `${label}-${pick.name}-wireframe.png`) });
    await page.click('#wireframe');
    const back = await page.evaluate(() => window.kilnView.state().wireframeMeshes);
    check(back === 0, `${label}: wireframe turns off again`, `${back} meshes still wireframe`);

    const toggle = page.locator('#materials input[data-material]').first();
    const key = await toggle.getAttribute('data-material');
    await toggle.click();
    const hidden = await page.evaluate(() => window.kilnView.state());
    const g = hidden.materials.find((m) => m.key === key);
    const hiddenShot = await shot();
    check(!(await toggle.isChecked()) && g && g.objects > 0 && g.visible === 0 &&
      hidden.materials.every((m) => m.key === key || m.visible === m.objects) && !hiddenShot.equals(base),
      `${label}: unticking material "${g?.label}" hides its primitives only and changes the picture`,
      JSON.stringify(hidden.materials));
    await page.screenshot({ path: path.join(outDir, `${label}-${pick.name}-hidden-${g?.label}.png`) });
    await toggle.click();
    const shownAgain = await page.evaluate(() => window.kilnView.state().materials.every((m) => m.visible === m.objects));
    check(shownAgain, `${label}: ticking it again shows everything`);
  } catch (err) {
    check(false, `${label}: page`, err.message.split('\n')[0]);
  } finally {
    await page.close();
  }
  check(problems.length === 0, `${label}: no page errors and no requests outside kiln view`, problems.join('; '));
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  if (!args) {
    console.error(usage());
    process.exit(EXIT_USAGE);
  }
  const chromium = await requireBrowser('view-test');
  await mkdir(args.out, { recursive: true });

  const browser = await launch(chromium, { width: 960, height: 600 });
  const { context } = browser;
  try {
    for (const [bad, why] of [[path.join(args.out, 'no-such-folder'), 'no such directory'], [args.kiln, 'not a directory']]) {
      const e = await startKiln(args.kiln, bad, ['--port', '0']).exited;
      check(e.code === 1 && e.err().includes(why), `kiln view ${bad} exits 1: ${why}`, `exit ${e.code ?? e.signal}: ${e.err().trim()}`);
    }
    for (const dir of args.dirs) {
      if (!check(previewsIn(dir).length > 0, `${dir}: has previews to view`)) continue;
      const kiln = startKiln(args.kiln, dir, ['--port', '0']);
      let port = null;
      try {
        const s = await kiln.started;
        port = s.port;
        const want = await checkServer(dir, s.port, s.count);
        await checkPage(context, s.url, dir, want, args.out);

        const second = startKiln(args.kiln, dir, ['--port', String(s.port)]);
        const e = await second.exited;
        check(e.code === 1 && e.err().includes(`port ${s.port}`), `${dir}: a second kiln view on port ${s.port} exits 1 naming the port`,
          `exit ${e.code ?? e.signal}: ${e.err().trim()}`);
      } catch (err) {
        check(false, `${dir}: kiln view`, err.message);
      }
      kiln.child.kill('SIGTERM');
      const e = await kiln.exited;
      check(e.code === 0, `${dir}: kiln view exits 0 on SIGTERM`, `exit ${e.code ?? e.signal}: ${e.err().trim()}`);
      if (port !== null) check(!(await connects('127.0.0.1', port)), `${dir}: port ${port} is closed after exit`);
    }
  } finally {
    await browser.close();
  }
  console.log(`view-test: screenshots in ${args.out}`);
  console.log(`view-test: ${passed} passed, ${failed} failed`);
  process.exit(failed ? EXIT_FAILED : 0);
}

await main();
