//! Writing a command's report to standard output. A reader that stops
//! early (`prism explain … | head`) closes the pipe: that ends the output
//! quietly, as it does for other Unix tools, instead of a panic.

use crate::Failure;
use std::io::{ErrorKind, Write};

/// Writes `text` to standard output; a closed pipe is not an error.
pub fn print(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != ErrorKind::BrokenPipe => Err(Failure::Internal(format!(
            "cannot write to standard output: {e}"
        ))),
        _ => Ok(()),
    }
}
