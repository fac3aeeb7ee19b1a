//! The instance expansion budget. An included file is read once and
//! placed by reference (`Node::Instance`), but the world flattens every
//! placement into primitives of its own, so instances of instances multiply:
//! 40 files each placing the next twice make 2^40 spheres out of 40 lines.
//! Such a scene is refused right after it is read, with the chain of files
//! that multiplies, before anything counts or builds it.

use crate::diagnostics::Diagnostic;
use crate::scene::{Node, Scene, SubsceneId};
use std::path::Path;

/// Primitives (shapes and triangles) a scene may expand to. Above the
/// largest meshes in use (28 M triangles) and well below what a 64-bit
/// machine could build a world for.
pub const MAX_EXPANDED_PRIMITIVES: u64 = 1 << 27;

/// Include chains are at most this deep (`LoadContext::include`), so the
/// recursion over subscenes is bounded.
const MAX_DEPTH: usize = 70;

/// Refuses `scene` (read from `path`) if its instances expand to more than
/// `MAX_EXPANDED_PRIMITIVES` primitives; the note names the chain of files
/// that multiplies and how many times each is placed.
pub fn check(scene: &Scene, path: &Path) -> Result<(), Diagnostic> {
    let mut counts = Counts {
        scene,
        memo: vec![None; scene.subscenes.len()],
    };
    let total = counts.node(&scene.root, 0);
    if total <= MAX_EXPANDED_PRIMITIVES {
        return Ok(());
    }
    let mut chain = vec![path.display().to_string()];
    let mut at = &scene.root;
    for _ in 0..MAX_DEPTH {
        let placements = instances(at);
        let Some(&id) = placements.iter().max_by_key(|id| counts.subscene(**id, 0)) else {
            break;
        };
        let times = placements.iter().filter(|i| **i == id).count();
        let sub = &scene.subscenes[id as usize];
        chain.push(format!("{} ({times}×)", sub.path.display()));
        at = &sub.root;
    }
    Err(Diagnostic::file_error(
        path,
        format!(
            "the instances expand to {} primitives, more than the limit of {MAX_EXPANDED_PRIMITIVES}",
            if total == u64::MAX {
                "more than 2^64".to_string()
            } else {
                total.to_string()
            }
        ),
    )
    .with_note(format!("placed by: {}", chain.join(" -> "))))
}

struct Counts<'s> {
    scene: &'s Scene,
    memo: Vec<Option<u64>>,
}

impl Counts<'_> {
    fn subscene(&mut self, id: SubsceneId, depth: usize) -> u64 {
        let i = id as usize;
        if let Some(Some(n)) = self.memo.get(i) {
            return *n;
        }
        let Some(sub) = self.scene.subscenes.get(i) else {
            return 0;
        };
        if depth > MAX_DEPTH {
            return u64::MAX;
        }
        let n = self.node(&sub.root, depth + 1);
        self.memo[i] = Some(n);
        n
    }

    fn node(&mut self, root: &Node, depth: usize) -> u64 {
        let mut total: u64 = 0;
        let mut stack = vec![root];
        while let Some(node) = stack.pop() {
            let n = match node {
                Node::Shape { .. } => 1,
                Node::Triangles { tris, .. } => tris.len() as u64,
                Node::Group { children, .. } | Node::Csg { children, .. } => {
                    stack.extend(children.iter());
                    0
                }
                Node::Instance(id) => self.subscene(*id, depth),
            };
            total = total.saturating_add(n);
        }
        total
    }
}

/// The instances directly under `root` (not inside other instances).
fn instances(root: &Node) -> Vec<SubsceneId> {
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(node) = stack.pop() {
        match node {
            Node::Group { children, .. } | Node::Csg { children, .. } => {
                stack.extend(children.iter())
            }
            Node::Instance(id) => out.push(*id),
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::reader::{load_from, LoadOptions, MemoryFiles};
    use std::path::Path;
    use std::sync::Arc;

    #[test]
    fn doubling_instance_chains_are_refused_with_their_chain() {
        // Dialect c: level i includes level i+1 and places it twice.
        let levels = 40;
        let mut files = MemoryFiles::new();
        for i in 1..levels {
            files.insert(
                format!("l{i}.ray"),
                format!(
                    "#ray_file l{}.ray\n#ray_file_instance 0\n#ray_file_instance 0\n",
                    i + 1
                )
                .into_bytes(),
            );
        }
        files.insert(
            format!("l{levels}.ray"),
            b"#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !m!\n#shape_sphere 0 0 0 0 1\n"
                .to_vec(),
        );
        let top =
            b"// top\n#camera 0 0 5 0 0 -1 0 1 0 0.5\n#ray_file l1.ray\n#ray_file_instance 0\n";
        let loaded = load_from(
            Path::new("top.ray"),
            Some(Arc::from(&top[..])),
            Arc::new(files),
            &LoadOptions::default(),
        );
        let e = loaded.result.expect_err("2^39 spheres");
        assert!(e.message.contains("more than the limit"), "{}", e.message);
        let note = &e.notes[0];
        assert!(
            note.starts_with("placed by: top.ray -> ./l1.ray (1×) -> ./l2.ray (2×)"),
            "{note}"
        );
        assert!(note.ends_with("l40.ray (2×)"), "{note}");
    }
}
