// Cargo's runner for wasm32-wasip1 test binaries (web/test.sh runs the
// SIMD128 kernel's agreement test with it): Node's WASI, the working
// folder preopened, the test's arguments passed through.
import { readFile } from 'node:fs/promises';
import { WASI } from 'node:wasi';

const [wasm, ...args] = process.argv.slice(2);
const wasi = new WASI({ version: 'preview1', args: [wasm, ...args], env: process.env, preopens: { '.': '.' } });
const module = await WebAssembly.compile(await readFile(wasm));
const instance = await WebAssembly.instantiate(module, wasi.getImportObject());
process.exitCode = wasi.start(instance);
