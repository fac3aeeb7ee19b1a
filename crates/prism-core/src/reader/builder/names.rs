//! A file's table of named definitions (materials, macros, included files):
//! the last definition of a name wins, and the reader hears where the one it
//! replaced was, for its warning.

use crate::diagnostics::Span;
use std::collections::HashMap;

pub(crate) struct Names<'t, V> {
    defined: HashMap<&'t str, (V, Span)>,
}

impl<'t, V> Default for Names<'t, V> {
    fn default() -> Self {
        Names {
            defined: HashMap::new(),
        }
    }
}

impl<'t, V> Names<'t, V> {
    /// Defines `name` at `span`; the span of the definition it replaces, if
    /// any.
    pub(crate) fn define(&mut self, name: &'t str, value: V, span: Span) -> Option<Span> {
        self.defined
            .insert(name, (value, span))
            .map(|(_, first)| first)
    }

    pub(crate) fn get(&self, name: &str) -> Option<&V> {
        self.defined.get(name).map(|(value, _)| value)
    }

    pub(crate) fn get_mut(&mut self, name: &str) -> Option<&mut V> {
        self.defined.get_mut(name).map(|(value, _)| value)
    }

    /// Up to `limit` defined names in sorted order, and whether there are
    /// more: the note of an "unknown name" error.
    pub(crate) fn listed(&self, limit: usize) -> (Vec<&'t str>, bool) {
        let mut names: Vec<&'t str> = self.defined.keys().copied().collect();
        names.sort_unstable();
        let more = names.len() > limit;
        names.truncate(limit);
        (names, more)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_definition_wins_and_names_the_first() {
        let mut names = Names::default();
        assert_eq!(names.define("red", 1, Span::new(0, 0, 3)), None);
        assert_eq!(
            names.define("red", 2, Span::new(0, 10, 13)),
            Some(Span::new(0, 0, 3))
        );
        assert_eq!(names.get("red"), Some(&2));
        assert_eq!(names.get("blue"), None);
        *names.get_mut("red").unwrap() = 5;
        assert_eq!(names.get("red"), Some(&5));
    }

    #[test]
    fn listed_names_are_sorted_and_cut() {
        let mut names = Names::default();
        for (i, n) in ["c", "a", "d", "b"].into_iter().enumerate() {
            names.define(n, i, Span::new(0, 0, 0));
        }
        assert_eq!(names.listed(3), (vec!["a", "b", "c"], true));
        assert_eq!(names.listed(4), (vec!["a", "b", "c", "d"], false));
        assert_eq!(Names::<u8>::default().listed(3), (vec![], false));
    }
}
