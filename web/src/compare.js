// "Compare with my image": the student picks or drops their own render and
// the page shows `prism diff`'s numbers for it against the page's current
// render (computed in a worker by prism-web, the same code as the CLI's),
// their image as read, and a map of where the two differ. ꟻLIP is the
// command line's only. `<section id="compare" data-state>` is "waiting"
// (for a render), "comparing", "done" or "error".

export const IMAGE_EXTENSIONS = ['.png', '.ppm', '.pgm', '.pnm', '.bmp', '.tga', '.jpg', '.jpeg', '.pfm', '.exr'];

export function isImage(name) {
  return IMAGE_EXTENSIONS.some((e) => name.toLowerCase().endsWith(e));
}

function draw(canvas, width, height, rgba) {
  canvas.width = width;
  canvas.height = height;
  canvas.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(rgba.buffer), width, height), 0, 0);
}

// `pool`: the RenderPool; `render`: the page's <canvas id="image">.
export function createCompare(pool, render) {
  const $ = (id) => document.getElementById(id);
  const section = $('compare');
  const text = $('compare-text');
  const pictures = $('compare-pictures');
  let mine = null; // { name, bytes }
  let renderState = 'rendering';
  let latest = 0;

  function show(state, message, isError = false) {
    section.dataset.state = state;
    text.textContent = message;
    text.classList.toggle('error', isError);
    if (state !== 'done') {
      pictures.hidden = true;
      delete section.dataset.json;
    }
  }

  async function run() {
    if (!mine) return;
    $('compare-clear').hidden = false;
    if (renderState === 'rendering') {
      show('waiting', `${mine.name}: waiting for the render to finish…`);
      return;
    }
    if (renderState !== 'done') {
      show('error', `${mine.name}: the render did not finish; render the scene to compare with it\n`, true);
      return;
    }
    latest += 1;
    const id = latest;
    show('comparing', `comparing ${mine.name} with the page's render…`);
    const { width, height } = render;
    const frame = render.getContext('2d').getImageData(0, 0, width, height).data;
    const r = await pool.compare({
      reference: new Uint8Array(frame.buffer), width, height, name: mine.name, bytes: mine.bytes.slice(),
    });
    if (id !== latest || !mine) return;
    if (!r.ok) {
      show('error', r.error.text, true);
      return;
    }
    draw($('compare-mine'), r.width, r.height, r.mine);
    draw($('compare-heatmap'), r.width, r.height, r.heatmap);
    pictures.hidden = false;
    show('done', r.text);
    section.dataset.json = r.json;
  }

  function use(name, bytes) {
    mine = { name, bytes };
    run();
  }

  function clear() {
    mine = null;
    latest += 1;
    $('compare-clear').hidden = true;
    $('compare-file').value = '';
    show('', '');
  }

  $('compare-file').onchange = async (e) => {
    const f = e.target.files[0];
    if (f) use(f.name, new Uint8Array(await f.arrayBuffer()));
  };
  $('compare-clear').onclick = clear;
  const zone = $('compare-drop');
  zone.addEventListener('dragover', (e) => { e.preventDefault(); zone.classList.add('over'); });
  zone.addEventListener('dragleave', () => zone.classList.remove('over'));
  zone.addEventListener('drop', async (e) => {
    // Not a scene: the page's own drop handler must not see it.
    e.preventDefault();
    e.stopPropagation();
    zone.classList.remove('over');
    document.getElementById('drop-overlay').hidden = true;
    const f = e.dataTransfer.files[0];
    if (f) use(f.name, new Uint8Array(await f.arrayBuffer()));
  });

  return {
    use,
    // The page's render began, or ended ("done", "stopped", "error"); a
    // picked image is compared again with each finished render.
    renderStarted() {
      renderState = 'rendering';
      latest += 1;
      run();
    },
    renderEnded(state) {
      renderState = state;
      run();
    },
  };
}
