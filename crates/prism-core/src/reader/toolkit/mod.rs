//! What the readers' grammars stand on and would otherwise each carry a
//! copy of. Nothing here knows a dialect: where dialects differ (a
//! message's wording, a precision), the reader passes its choice in.

pub(crate) mod args;
pub(crate) mod camera;
pub(crate) mod degenerate;
pub(crate) mod index;
pub(crate) mod tally;
pub(crate) mod values;
