//! The library's error: what went wrong, typed by whose problem it is.

use crate::diagnostics::{Diagnostic, SourceMap};
use std::fmt;

/// Why a load or a render did not produce its result.
#[derive(Debug)]
pub enum Error {
    /// The scene's files are wrong: every diagnostic found (warnings and
    /// the error that stopped the load, in file order), each with its file,
    /// line and column, and the sources to print them with.
    Scene {
        /// Every diagnostic, the error last.
        diagnostics: Vec<Diagnostic>,
        /// The text of every file read, for [`SourceMap::render`].
        sources: SourceMap,
    },
    /// The scene loaded, but cannot be rendered as asked: options out of
    /// range, an unusable camera, a world larger than the BVH holds.
    Render {
        /// What is wrong.
        message: String,
        /// Hints on how to fix it.
        notes: Vec<String>,
    },
    /// The render was cancelled before it finished (no image is returned).
    Cancelled,
    /// Reading or writing outside the scene's own files failed.
    Io(std::io::Error),
}

impl Error {
    /// A render-time problem reported the way the renderer phrases it (a
    /// diagnostic with no source position): its message and notes, the
    /// file it names, if any, in front.
    pub(crate) fn from_render(d: Diagnostic) -> Error {
        let message = match &d.path {
            Some(path) => format!("{}: {}", path.display(), d.message),
            None => d.message,
        };
        Error::Render {
            message,
            notes: d.notes,
        }
    }
}

impl fmt::Display for Error {
    /// Scene errors as a compiler prints them (`file:line:col: error: …`
    /// with the source line and a caret), one after another; the others as
    /// one line with their notes.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Scene {
                diagnostics,
                sources,
            } => {
                for d in diagnostics {
                    f.write_str(&sources.render(d))?;
                }
                Ok(())
            }
            Error::Render { message, notes } => {
                write!(f, "error: {message}")?;
                for n in notes {
                    write!(f, "\n  = note: {n}")?;
                }
                Ok(())
            }
            Error::Cancelled => f.write_str("error: the render was cancelled"),
            Error::Io(e) => write!(f, "error: {e}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Error {
        Error::Io(e)
    }
}
