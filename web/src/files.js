// Scenes the user brings: dropped or picked files and folders, as a map of
// relative names to bytes, and which of them is the scene to render.

const SCENE_EXTENSIONS = ['.ray', '.nff', '.obj', '.ply'];

function readEntry(entry, prefix, out) {
  if (entry.isFile) {
    return new Promise((resolve, reject) => entry.file(async (f) => {
      out.set(prefix + entry.name, new Uint8Array(await f.arrayBuffer()));
      resolve();
    }, reject));
  }
  const reader = entry.createReader();
  const all = [];
  // readEntries returns at most 100 entries a call: read until it is empty.
  const next = () => new Promise((resolve, reject) => reader.readEntries(resolve, reject));
  return (async () => {
    for (let batch = await next(); batch.length > 0; batch = await next()) all.push(...batch);
    await Promise.all(all.map((e) => readEntry(e, `${prefix}${entry.name}/`, out)));
  })();
}

// The files of a drop: folders through their entries (names relative to
// the folder dropped, so a scene's includes resolve as on disk), plain
// files by name.
export async function droppedFiles(dataTransfer) {
  const out = new Map();
  const entries = [...dataTransfer.items]
    .map((i) => (i.kind === 'file' && i.webkitGetAsEntry ? i.webkitGetAsEntry() : null));
  if (entries.length > 0 && entries.every((e) => e)) {
    if (entries.length === 1 && entries[0].isDirectory) {
      await readEntry(entries[0], '', out);
      return stripFolder(out, entries[0].name);
    }
    await Promise.all(entries.map((e) => readEntry(e, '', out)));
    return out;
  }
  for (const f of dataTransfer.files) out.set(f.name, new Uint8Array(await f.arrayBuffer()));
  return out;
}

// Files from an <input type=file>, a folder's under their relative paths.
export async function pickedFiles(fileList) {
  const out = new Map();
  for (const f of fileList) {
    out.set(f.webkitRelativePath || f.name, new Uint8Array(await f.arrayBuffer()));
  }
  const folder = [...out.keys()][0]?.split('/')[0];
  const inFolder = folder && [...out.keys()].every((k) => k.startsWith(`${folder}/`));
  return inFolder ? stripFolder(out, folder) : out;
}

function stripFolder(files, folder) {
  const out = new Map();
  for (const [k, v] of files) out.set(k.startsWith(`${folder}/`) ? k.slice(folder.length + 1) : k, v);
  return out;
}

// The scene among `files`: a file with a scene extension that no other
// such file names (an include is named by its includer), the shallowest
// first, `.ray` before the others.
export function chooseScene(files) {
  const candidates = [...files.keys()]
    .filter((k) => SCENE_EXTENSIONS.some((e) => k.toLowerCase().endsWith(e)));
  if (candidates.length === 0) return null;
  const text = new Map(candidates.map((k) => [k, new TextDecoder().decode(files.get(k))]));
  const base = (k) => k.split('/').pop();
  const named = (k) => candidates.some((o) => o !== k && text.get(o).includes(base(k)));
  const rank = (k) => [named(k) ? 1 : 0, k.split('/').length, k.toLowerCase().endsWith('.ray') ? 0 : 1];
  candidates.sort((a, b) => {
    const ra = rank(a);
    const rb = rank(b);
    for (let i = 0; i < ra.length; i += 1) if (ra[i] !== rb[i]) return ra[i] - rb[i];
    return a.localeCompare(b);
  });
  return candidates[0];
}

// Text for the editor, or null for a binary file.
export function asText(bytes) {
  if (bytes.includes(0)) return null;
  try {
    return new TextDecoder('utf-8', { fatal: true }).decode(bytes);
  } catch {
    return null;
  }
}
