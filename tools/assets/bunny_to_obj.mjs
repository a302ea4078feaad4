// Converts the npm package `bunny` (the Stanford bunny, low-resolution reconstruction) to a
// Wavefront OBJ file.
//
// Provenance: the mesh is part of the Stanford 3D Scanning Repository
// (Stanford University Computer Graphics Laboratory, graphics.stanford.edu/data/3Dscanrep);
// the npm package `bunny` 1.0.1 by Mikola Lysenko ships its vertices (`positions`) and
// triangles (`cells`, 0-based), license field "Public Domain". Coordinates are copied as they
// are (y up, about 10 units tall, base at y = 0); scenes scale and place it.
//
// Usage (the package is installed into a temporary folder, not into the project):
//   npm install --prefix /tmp/bunny-npm bunny
//   node tools/assets/bunny_to_obj.mjs /tmp/bunny-npm volumes/bunny.obj
import { createRequire } from "node:module";
import { writeFileSync } from "node:fs";
import { join, resolve } from "node:path";

const [prefix, out] = process.argv.slice(2);
if (!prefix || !out) {
  console.error("usage: node tools/assets/bunny_to_obj.mjs NPM_PREFIX OUT.obj");
  process.exit(2);
}
const require = createRequire(join(resolve(prefix), "node_modules", "index.js"));
const bunny = require("bunny");
const version = require("bunny/package.json").version;
const lines = [
  "# The Stanford bunny (Stanford 3D Scanning Repository, graphics.stanford.edu/data/3Dscanrep),",
  `# converted from the npm package bunny ${version} (Mikola Lysenko) by tools/assets/bunny_to_obj.mjs.`,
  `# ${bunny.positions.length} vertices, ${bunny.cells.length} triangles; y up, base at y = 0.`,
];
for (const [x, y, z] of bunny.positions) lines.push(`v ${x} ${y} ${z}`);
for (const [a, b, c] of bunny.cells) lines.push(`f ${a + 1} ${b + 1} ${c + 1}`);
writeFileSync(out, lines.join("\n") + "\n");
console.log(`wrote ${out}: ${bunny.positions.length} vertices, ${bunny.cells.length} triangles`);
