// Reference MikkTSpace tangents (the `mikktspace` package: the reference
// algorithm compiled to WebAssembly) for an unindexed triangle list.
//   node mikktspace-reference.mjs in.json out.json
// in.json: {"position": [x, y, z, ...], "normal": [...], "uv": [u, v, ...]}
// out.json: {"tangent": [x, y, z, w, ...]}, one per input vertex.
import { readFileSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const { generateTangents } = require("mikktspace");

const [input, output] = process.argv.slice(2);
if (!input || !output) {
  console.error("usage: node mikktspace-reference.mjs in.json out.json");
  process.exit(2);
}
const mesh = JSON.parse(readFileSync(input, "utf8"));
const tangents = generateTangents(
  new Float32Array(mesh.position),
  new Float32Array(mesh.normal),
  new Float32Array(mesh.uv),
);
writeFileSync(output, JSON.stringify({ tangent: Array.from(tangents) }));
