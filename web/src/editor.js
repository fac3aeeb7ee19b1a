// The scene editor: CodeMirror 6 with line numbers and the scene's
// diagnostics marked where the CLI points (line, column).
import { EditorState, Annotation, Compartment } from '@codemirror/state';
import { EditorView, lineNumbers, keymap, highlightActiveLine } from '@codemirror/view';
import { defaultKeymap, history, historyKeymap } from '@codemirror/commands';
import { lintGutter, setDiagnostics } from '@codemirror/lint';

// Marks the page's own replacements of the text, which are not edits.
const replaced = Annotation.define();
// Binary files (a binary PLY) are shown as a note, not edited.
const editable = new Compartment();

export function createEditor(parent, onEdit) {
  const view = new EditorView({
    parent,
    state: EditorState.create({
      doc: '',
      extensions: [
        lineNumbers(), highlightActiveLine(), history(), lintGutter(),
        editable.of(EditorView.editable.of(true)),
        keymap.of([...defaultKeymap, ...historyKeymap]),
        EditorView.updateListener.of((u) => {
          if (u.docChanged && !u.transactions.some((t) => t.annotation(replaced))) onEdit();
        }),
      ],
    }),
  });
  return {
    text: () => view.state.doc.toString(),
    setText(text, canEdit) {
      view.dispatch({
        changes: { from: 0, to: view.state.doc.length, insert: text },
        annotations: replaced.of(true),
        effects: editable.reconfigure(EditorView.editable.of(canEdit)),
      });
    },
    // `notes` are prism-web's diagnostics; those about the file in the
    // editor get a mark from their column to the end of the token there.
    mark(notes, path) {
      const doc = view.state.doc;
      const marks = [];
      for (const n of notes) {
        if (n.path !== path || !n.line || n.line > doc.lines) continue;
        const line = doc.line(n.line);
        const from = Math.min(line.from + Math.max(0, (n.column ?? 1) - 1), line.to);
        const token = /^\S+/.exec(line.text.slice(from - line.from));
        const to = token ? from + token[0].length : Math.min(from + 1, line.to);
        marks.push({ from, to, severity: n.severity === 'error' ? 'error' : 'warning', message: n.text });
      }
      view.dispatch(setDiagnostics(view.state, marks));
    },
  };
}
