// One JavaScript plugin into a component, with componentize-js (the package.json here pins it):
//   node componentize.mjs APP.js WIT_DIR WORLD OUT.wasm
// The component imports only what its WIT world names: WASI's random, clocks, stdio and http
// are left out, so the host's sandbox links it like any Rust plugin.
import { componentize } from '@bytecodealliance/componentize-js';
import { readFile, writeFile } from 'node:fs/promises';

const [source, witPath, worldName, out] = process.argv.slice(2);
if (!out) {
  console.error('usage: node componentize.mjs APP.js WIT_DIR WORLD OUT.wasm');
  process.exit(2);
}
const { component } = await componentize(await readFile(source, 'utf8'), {
  witPath,
  worldName,
  disableFeatures: ['random', 'stdio', 'clocks', 'http', 'fetch-event'],
});
await writeFile(out, component);
