//! A condition that may occur many times in a file but is reported once:
//! how many times, and where the first was. Each reader words the report.

use crate::diagnostics::Span;

#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tally {
    count: usize,
    first: Option<Span>,
}

impl Tally {
    pub(crate) fn add(&mut self, span: Span) {
        self.count += 1;
        self.first.get_or_insert(span);
    }

    /// The count and the first place, once there is one.
    pub(crate) fn report(&self) -> Option<(usize, Span)> {
        self.first.map(|span| (self.count, span))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_keeps_the_first_place() {
        let mut t = Tally::default();
        assert_eq!(t.report(), None);
        t.add(Span::new(0, 5, 9));
        t.add(Span::new(0, 1, 2));
        assert_eq!(t.report(), Some((2, Span::new(0, 5, 9))));
    }
}
