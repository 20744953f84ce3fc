// node check-openapi.mjs KILN_BINARY OPENAPI.json
// Checks the OpenAPI description of `kiln serve` against the OpenAPI 3
// schema, then holds a real server to it: starts `kiln serve` on a free
// loopback port, makes requests that reach each route and each kind of
// answer, and checks that every answer's status is one the description lists
// for that operation and that every JSON body matches the schema it gives.
// Exits 1 on any mismatch, 2 on bad usage, 3 when the npm packages are not
// installed (run `npm ci --prefix tests/tools`).
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

let Validator, Ajv;
try {
  ({ Validator } = await import("@seriousme/openapi-schema-validator"));
  ({ default: Ajv } = await import("ajv"));
} catch {
  console.error("check-openapi: packages missing; run: npm ci --prefix tests/tools");
  process.exit(3);
}

const [kiln, docPath] = process.argv.slice(2);
if (!kiln || !docPath) {
  console.error("usage: node check-openapi.mjs KILN_BINARY OPENAPI.json");
  process.exit(2);
}

let failures = 0;
const fail = (msg) => {
  failures++;
  console.error(`check-openapi: ${msg}`);
};

const doc = JSON.parse(readFileSync(docPath, "utf8"));
const validator = new Validator();
const res = await validator.validate(doc);
if (!res.valid) fail(`${docPath} is not valid OpenAPI: ${JSON.stringify(res.errors, null, 2)}`);
else console.log(`${docPath}: valid OpenAPI ${validator.version}`);

// A response schema compiled with the document's components beside it, so
// that its "#/components/schemas/..." references resolve.
const ajv = new Ajv({ strict: false, allErrors: true });
// kiln writes times as UTC with milliseconds.
ajv.addFormat("date-time", /^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z$/);
const validators = new Map();
function validatorFor(schema) {
  const key = JSON.stringify(schema);
  if (!validators.has(key)) validators.set(key, ajv.compile({ ...schema, components: doc.components }));
  return validators.get(key);
}

// The description's operation for a concrete path: {id} and {name} match one segment.
function operation(method, path) {
  for (const [template, item] of Object.entries(doc.paths)) {
    const re = new RegExp("^" + template.replace(/\{[^}]+\}/g, "[^/]+") + "$");
    if (re.test(path) && item[method]) return { template, op: item[method] };
  }
  return null;
}

const data = mkdtempSync(join(tmpdir(), "kiln-openapi-"));
const server = spawn(kiln, ["serve", "--listen", "127.0.0.1:0", "--data", join(data, "d"), "--no-cache"], {
  stdio: ["ignore", "pipe", "inherit"],
});
const base = await new Promise((resolve, reject) => {
  let out = "";
  server.stdout.on("data", (chunk) => {
    out += chunk;
    const m = out.match(/listening on (http:\/\/127\.0\.0\.1:\d+)\//);
    if (m) resolve(m[1]);
  });
  server.on("exit", (code) => reject(new Error(`kiln serve exited with ${code} before listening`)));
  setTimeout(() => reject(new Error("kiln serve did not start within 60 s")), 60000).unref();
});

const seen = new Set();
const t0 = Date.now();
async function call(method, path, { body, type, expect } = {}) {
  if (process.env.CHECK_OPENAPI_VERBOSE) console.log(`${Date.now() - t0} ms: ${method} ${path}`);
  const r = await fetch(base + path, {
    method: method.toUpperCase(),
    body,
    headers: type ? { "Content-Type": type } : {},
  });
  const text = await r.text();
  const where = `${method.toUpperCase()} ${path} -> ${r.status}`;
  if (expect !== undefined && r.status !== expect) fail(`${where}: expected ${expect}: ${text}`);
  const found = operation(method, path.split("?")[0]);
  if (!found) {
    fail(`${where}: the description has no such operation`);
    return { status: r.status, text };
  }
  const answer = found.op.responses[String(r.status)];
  seen.add(`${method} ${found.template} ${r.status}`);
  if (!answer) {
    fail(`${where}: status not described for ${method} ${found.template}`);
    return { status: r.status, text };
  }
  const type_ = (r.headers.get("content-type") || "").split(";")[0];
  let json;
  if (type_ === "application/json") {
    json = JSON.parse(text);
    const schema = answer.content?.["application/json"]?.schema;
    if (!schema) fail(`${where}: a JSON body where the description gives none`);
    else {
      const v = validatorFor(schema);
      if (!v(json)) fail(`${where}: body does not match its schema: ${ajv.errorsText(v.errors)}\n${text}`);
    }
  } else if (answer.content && !answer.content[type_]) {
    fail(`${where}: Content-Type ${type_} is not one the description lists`);
  }
  return { status: r.status, text, json };
}

const project = JSON.stringify({
  kiln: 1,
  name: "api",
  ops: [{ id: "n", op: "texture.perlin", params: { width: 8, height: 8 } }],
  exports: [{ name: "n", texture: "n" }],
});
try {
  const created = await call("post", "/v1/bakes", { body: project, type: "application/json", expect: 201 });
  const id = created.json.id;
  await call("post", "/v1/bakes", { body: project, type: "application/json", expect: 200 });
  let bake;
  for (let i = 0; i < 600; i++) {
    bake = await call("get", `/v1/bakes/${id}`, { expect: 200 });
    if (bake.json.state === "done" || bake.json.state === "failed") break;
    await new Promise((r) => setTimeout(r, 50));
  }
  if (bake.json.state !== "done") fail(`bake ${id} ended ${bake.json.state}`);
  for (const f of bake.json.files ?? []) await call("get", f.url, { expect: 200 });
  await call("get", "/v1/bakes?limit=10", { expect: 200 });
  await call("get", "/v1/bakes?limit=0", { expect: 400 });
  await call("get", "/v1/health", { expect: 200 });
  await call("get", "/metrics", { expect: 200 });
  await call("get", "/v1/openapi.json", { expect: 200 });
  await call("delete", `/v1/bakes/${id}`, { expect: 409 });
  await call("get", "/v1/bakes/nosuch", { expect: 404 });
  await call("delete", "/v1/bakes/nosuch", { expect: 404 });
  await call("get", `/v1/bakes/${id}/files/nosuch.png`, { expect: 404 });
  await call("post", "/v1/bakes", { body: project.replace('"width"', '"widht"'), type: "application/json", expect: 422 });
  await call("post", "/v1/bakes", { body: project, type: "text/plain", expect: 415 });
  await call("post", "/v1/bakes?jbos=1", { body: project, type: "application/json", expect: 400 });
  await call("post", "/v1/bakes", { body: "not a tar", type: "application/x-tar", expect: 400 });
  // One bake queued behind a running one, cancelled from the queue.
  // Ambient occlusion baked from a bumpy sphere: seconds of ops, little to write.
  const slow = JSON.stringify({
    kiln: 1,
    name: "slow",
    ops: [
      { id: "low", op: "mesh.sphere", params: { segments: 32, rings: 16 } },
      { id: "smooth", op: "mesh.subdivide", in: ["low"], params: { levels: 2 } },
      { id: "bumpy", op: "mesh.noise", in: ["smooth"], params: { amplitude: 0.1, frequency: 3.0 } },
      {
        id: "ao",
        op: "texture.bake",
        in: { low: "low", high: "bumpy" },
        params: { map: "ao", width: 256, height: 256, samples: 4, rays: 64, frontal_distance: 0.2, rear_distance: 0.2 },
      },
    ],
    exports: [{ name: "ao", texture: "ao" }],
  });
  const running = await call("post", "/v1/bakes", { body: slow, type: "application/json", expect: 201 });
  const queued = await call("post", "/v1/bakes", { body: project.replace('"api"', '"api2"'), type: "application/json", expect: 201 });
  await call("delete", `/v1/bakes/${queued.json.id}`, { expect: 200 });
  await call("delete", `/v1/bakes/${running.json.id}`);
} catch (e) {
  fail(`requests failed: ${e.stack || e}`);
}

server.kill("SIGTERM");
const code = await new Promise((resolve) => server.on("exit", (c) => resolve(c)));
if (code !== 0) fail(`kiln serve exited with ${code} after SIGTERM`);
rmSync(data, { recursive: true, force: true });
console.log(`check-openapi: ${seen.size} operation and status pairs answered as described`);
if (failures) {
  console.error(`check-openapi: ${failures} mismatch${failures === 1 ? "" : "es"}`);
  process.exit(1);
}
