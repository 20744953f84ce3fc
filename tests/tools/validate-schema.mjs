// node validate-schema.mjs SCHEMA.json PROJECT.kiln.json...
// Validates project files against the schema `kiln schema` prints (JSON
// Schema draft 2020-12, checked with Ajv). Prints each error with its JSON
// pointer; exits 1 if any file is invalid, 2 on bad usage, 3 when the npm
// packages are not installed (run `npm ci --prefix tests/tools`).
import { readFileSync } from "node:fs";

let Ajv2020;
try {
  ({ default: Ajv2020 } = await import("ajv/dist/2020.js"));
} catch {
  console.error("validate-schema: ajv is not installed; run: npm ci --prefix tests/tools");
  process.exit(3);
}

const [schemaPath, ...files] = process.argv.slice(2);
if (!schemaPath || files.length === 0) {
  console.error("usage: node validate-schema.mjs SCHEMA.json PROJECT.kiln.json...");
  process.exit(2);
}

const ajv = new Ajv2020({ allErrors: true, strict: false });
const validate = ajv.compile(JSON.parse(readFileSync(schemaPath, "utf8")));
let bad = 0;
for (const file of files) {
  const ok = validate(JSON.parse(readFileSync(file, "utf8")));
  if (ok) {
    console.log(`${file}: valid`);
  } else {
    bad++;
    console.log(`${file}: ${validate.errors.length} error(s)`);
    for (const e of validate.errors) console.log(`  ${e.instancePath || "/"}: ${e.message}`);
  }
}
process.exit(bad ? 1 : 0);
