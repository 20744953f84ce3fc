// Headless Chromium for the browser tests (render-gltf.mjs, view-test.mjs,
// normal-map-lighting.mjs): Debian's /usr/bin/chromium driven by
// playwright-core, which brings no browser of its own, with three.js from
// `kiln view`'s viewer folder; and what their pages' loopback servers share.

import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

export const EXIT_NOT_INSTALLED = 3;
export const CHROMIUM = '/usr/bin/chromium';

const toolsDir = path.dirname(fileURLToPath(import.meta.url));
export const viewerDir = path.resolve(toolsDir, '../../baker/cli/viewer');
export const threeDir = path.join(viewerDir, 'node_modules/three');

// Chromium must not reach out on a machine without network (updates, sync,
// QUIC probes, first-run pages). Without a GPU, WebGL runs on SwiftShader,
// software GL that Chromium only falls back to without a deprecation warning
// (and, in later versions, at all) when --enable-unsafe-swiftshader allows it.
export const CHROMIUM_ARGS = [
  '--headless',
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
];

async function loadPlaywright() {
  try {
    return (await import('playwright-core')).chromium;
  } catch (err) {
    if (err && err.code === 'ERR_MODULE_NOT_FOUND') return null;
    throw err;
  }
}

// Returns playwright's chromium, or exits 3 naming what to install.
export async function requireBrowser(tool) {
  const chromium = await loadPlaywright();
  const missing = [];
  const rel = (p) => path.relative(process.cwd(), p) || '.';
  if (!chromium) missing.push(`playwright-core is not installed: npm ci --prefix ${rel(toolsDir)}`);
  if (!existsSync(path.join(threeDir, 'build/three.module.js'))) {
    missing.push(`three is not installed: npm ci --prefix ${rel(viewerDir)}`);
  }
  if (!existsSync(CHROMIUM)) missing.push(`${CHROMIUM} is missing: apt-get install chromium`);
  if (missing.length) {
    for (const m of missing) console.error(`${tool}: ${m}`);
    console.error(`${tool}: (tools/install-deps and npm ci --prefix tests/tools install all of these)`);
    process.exit(EXIT_NOT_INSTALLED);
  }
  return chromium;
}

// A browser with a fresh, empty profile that close() removes again.
export async function launch(chromium, viewport) {
  const profile = mkdtempSync(path.join(os.tmpdir(), 'kiln-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    args: CHROMIUM_ARGS,
    viewport,
  });
  return {
    context,
    async close() {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

// Lets the page reach `origin` (and its own data: and blob: URLs) only; every
// other request is aborted and handed to `onOutside`.
export async function keepInside(target, origin, onOutside) {
  await target.route('**/*', (route) => {
    const u = route.request().url();
    if (u.startsWith(`${origin}/`) || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
    onOutside(u);
    return route.abort('blockedbyclient');
  });
}

// A report names files as the bake was told to write them: absolute, or
// relative to where kiln ran, which is usually not here. The report sits
// beside its outputs in every layout kiln's tests use, so that is the
// fallback.
export function resolveOutput(p, reportPath) {
  if (path.isAbsolute(p)) return p;
  if (existsSync(p)) return path.resolve(p);
  return path.join(path.dirname(reportPath), path.basename(p));
}

// no-cache, not no-store: Chromium reports a no-store response that the page
// reads as a stream (three's FileLoader does) as aborted now and then, though
// the page got every byte.
export function send(res, status, type, body) {
  const bytes = Buffer.from(body);
  res.writeHead(status, { 'Content-Type': type, 'Content-Length': bytes.length, 'Cache-Control': 'no-cache' });
  res.end(bytes);
}

// True when every URL path part names a file or folder inside its root: no
// empty, `.` or `..` part, no separator or NUL.
export function plainParts(parts) {
  return parts.length > 0 && !parts.some((p) => p === '' || p === '.' || p === '..' || /[\\/\0]/.test(p));
}

// `server` listening on a port of 127.0.0.1 the system picks.
export function listenOnLoopback(server) {
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));
  });
}
