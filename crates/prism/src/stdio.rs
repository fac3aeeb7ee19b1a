//! Standard output and error that never panic. A closed standard output
//! (`prism info scene.nff | head -1`) ends the command quietly with status
//! 141 (128 + SIGPIPE, what a shell reports for a tool the pipe killed); a
//! closed standard error loses the messages but not the exit status.

use crate::Failure;
use std::fmt;
use std::io::{self, Write};

/// Writes to standard output, flushed, so a closed pipe is seen here.
pub fn write_out(args: fmt::Arguments) -> Result<(), Failure> {
    let mut o = io::stdout().lock();
    o.write_fmt(args)
        .and_then(|_| o.flush())
        .map_err(|e| match e.kind() {
            io::ErrorKind::BrokenPipe => Failure::BrokenPipe,
            _ => Failure::Internal(format!("cannot write to standard output: {e}")),
        })
}

/// Writes to standard error, ignoring failures (there is nowhere left to
/// report them).
pub fn write_err(args: fmt::Arguments) {
    let _ = io::stderr().lock().write_fmt(args);
}

/// `print!` that returns `Err(Failure)` instead of panicking.
macro_rules! out {
    ($($t:tt)*) => { $crate::stdio::write_out(format_args!($($t)*)) };
}

/// `println!` that returns `Err(Failure)` instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => { $crate::stdio::write_out(format_args!("{}\n", format_args!($($t)*))) };
}

/// `eprint!` that never panics.
macro_rules! err {
    ($($t:tt)*) => { $crate::stdio::write_err(format_args!($($t)*)) };
}

/// `eprintln!` that never panics.
macro_rules! errln {
    ($($t:tt)*) => { $crate::stdio::write_err(format_args!("{}\n", format_args!($($t)*))) };
}

pub(crate) use {err, errln, out, outln};
