// Renders a scene with a pool of Web Workers: every worker loads the
// scene, then the page hands out the frame's tiles one at a time to
// whichever worker is free, so the frame fills in tile by tile and a Stop
// (or a newer render) ends it at the next tile.

const TILE = 32;

// The module compiled once, on the page, while the workers start: each
// worker instantiates the compiled module it is sent instead of fetching
// and compiling its own copy (the browser shares one compiled module among
// them). `null` when it cannot be compiled here; the workers then load it
// themselves, and report any failure as a render error.
function compileModule() {
  const url = new URL('pkg/prism_web_bg.wasm', document.baseURI);
  return WebAssembly.compileStreaming(fetch(url))
    .catch(() => fetch(url).then((r) => r.arrayBuffer()).then((b) => WebAssembly.compile(b)))
    .catch(() => null);
}

export function workerCount() {
  return Math.max(1, Math.min(navigator.hardwareConcurrency || 2, 16));
}

export class RenderPool {
  constructor(count) {
    this.workers = Array.from({ length: count }, () => new Worker('worker.js', { type: 'module' }));
    // Messages to a worker arrive in order: the module before any scene.
    this.ready = compileModule().then((module) => {
      if (module) for (const w of this.workers) w.postMessage({ type: 'module', module });
    });
    this.generation = 0;
    this.current = null;
    this.comparisons = new Map();
    this.comparisonId = 0;
    for (const w of this.workers) {
      w.onmessage = (e) => {
        if (e.data.type === 'compared') this.compared(e.data);
        else this.current?.receive(w, e.data);
      };
    }
  }

  // Compares a student's image with a frame on the first worker (after any
  // tile it has queued): `request` is { reference (RGBA8), width, height,
  // name, bytes }; resolves to the worker's `compared` message.
  compare(request) {
    this.comparisonId += 1;
    const id = this.comparisonId;
    return new Promise((resolve) => {
      this.comparisons.set(id, resolve);
      this.ready.then(() => {
        this.workers[0].postMessage({ type: 'compare', id, ...request }, [request.reference.buffer]);
      });
    });
  }

  compared(m) {
    const resolve = this.comparisons.get(m.id);
    this.comparisons.delete(m.id);
    resolve?.(m);
  }

  // Starts a render of `job` ({ name, text, files, options }); `hooks`:
  // tile(x, y, w, h, rgba), progress(done, total), loaded(width, height,
  // warnings), and finished({ ok, stopped, error, stats, aov }).
  start(job, hooks) {
    this.stop();
    this.generation += 1;
    this.current = new Frame(this, this.generation, job, hooks);
  }

  // Ends the current render; workers finish the tile they have.
  stop() {
    if (this.current && !this.current.over) this.current.end({ ok: false, stopped: true });
    this.current = null;
  }
}

class Frame {
  constructor(pool, gen, job, hooks) {
    Object.assign(this, { pool, gen, job, hooks });
    this.over = false;
    this.loaded = 0;
    this.loadMs = 0;
    this.rays = [0, 0, 0, 0];
    this.started = performance.now();
    const files = [...job.files];
    pool.ready.then(() => {
      if (this.over) return;
      for (const w of pool.workers) {
        w.postMessage({ type: 'load', gen, name: job.name, text: job.text, files, options: job.options });
      }
    });
  }

  receive(worker, m) {
    if (m.gen !== this.gen || this.over) return;
    if (m.type === 'failed') this.end({ ok: false, error: m.error });
    else if (m.type === 'loaded') this.onLoaded(worker, m);
    else if (m.type === 'tile') this.onTile(worker, m);
    else if (m.type === 'aov') this.finish(m.rgba);
  }

  onLoaded(worker, m) {
    this.loaded += 1;
    this.loadMs = Math.max(this.loadMs, m.ms);
    if (this.loaded === 1) {
      this.width = m.width;
      this.height = m.height;
      this.tiles = [];
      for (let y = 0; y < m.height; y += TILE) {
        for (let x = 0; x < m.width; x += TILE) {
          this.tiles.push([x, y, Math.min(x + TILE, m.width), Math.min(y + TILE, m.height)]);
        }
      }
      this.total = m.width * m.height;
      this.done = 0;
      this.renderStarted = performance.now();
      if (this.job.options.aov) this.raw = new Float32Array(3 * this.total);
      this.hooks.loaded(m.width, m.height, m.warnings);
    }
    this.next(worker);
  }

  next(worker) {
    const t = this.tiles.shift();
    if (!t) return;
    worker.postMessage({ type: 'tile', gen: this.gen, x0: t[0], y0: t[1], x1: t[2], y1: t[3] });
  }

  onTile(worker, m) {
    const w = m.x1 - m.x0;
    const h = m.y1 - m.y0;
    this.hooks.tile(m.x0, m.y0, w, h, m.rgba);
    if (this.raw) {
      for (let row = 0; row < h; row += 1) {
        const src = m.aov.subarray(3 * row * w, 3 * (row + 1) * w);
        this.raw.set(src, 3 * ((m.y0 + row) * this.width + m.x0));
      }
    }
    m.rays.forEach((n, i) => { this.rays[i] += n; });
    this.done += w * h;
    this.hooks.progress(this.done, this.total);
    if (this.done < this.total) {
      this.next(worker);
    } else if (this.raw) {
      // The 8-bit AOV needs the whole frame (depth is scaled by its nearest
      // and farthest hit): one worker maps it as `prism render` does.
      worker.postMessage({
        type: 'aov', gen: this.gen, kind: this.job.options.aov,
        width: this.width, height: this.height, raw: this.raw,
      }, [this.raw.buffer]);
    } else {
      this.finish(null);
    }
  }

  finish(aovRgba) {
    const now = performance.now();
    this.end({
      ok: true,
      aov: aovRgba,
      stats: {
        width: this.width,
        height: this.height,
        total: (now - this.started) / 1000,
        load: this.loadMs / 1000,
        render: (now - this.renderStarted) / 1000,
        rays: this.rays,
      },
    });
  }

  end(result) {
    this.over = true;
    this.hooks.finished(result);
  }
}
