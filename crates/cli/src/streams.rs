//! Output that a closed or full stream cannot turn into a panic or a lost run.
//!
//! - stdout carries a command's result (a listing, a table, a model): a closed stdout (the
//!   reader went away, `| head -1`) ends the command quietly with status 0 ([`Closed`]); any
//!   other failure (`>/dev/full`) is an error with status 1.
//! - stderr carries progress and notes: best effort. When it is closed or full the message is
//!   dropped and the command goes on, so a run whose log pipe closes still finishes.
use std::fmt;
use std::io::Write;

/// stdout was closed by its reader: the command stops writing and ends with status 0.
#[derive(Debug)]
pub struct Closed;

impl fmt::Display for Closed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("standard output was closed")
    }
}

impl std::error::Error for Closed {}

/// Write `args` to stdout and flush.
///
/// # Errors
/// [`Closed`] when the reader has gone; otherwise the write error, with context.
pub fn out(args: fmt::Arguments<'_>) -> anyhow::Result<()> {
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)
        .and_then(|()| o.flush())
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::BrokenPipe => anyhow::Error::new(Closed),
            _ => anyhow::Error::new(e).context("cannot write to standard output"),
        })
}

/// An error and its causes on one line, `a: b: c`, each cause said once: a cause whose text
/// its error already ends with (`x.json: Is a directory (os error 21)` over `Is a directory
/// (os error 21)`) is not repeated.
pub fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// Write `args` to stderr, best effort: a closed or full stderr drops the message.
pub fn note(args: fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// `println!` to stdout through [`out`]: evaluates to `anyhow::Result<()>`.
macro_rules! outln {
    ($($t:tt)*) => {
        crate::streams::out(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `print!` to stdout through [`out`].
macro_rules! outp {
    ($($t:tt)*) => {
        crate::streams::out(format_args!($($t)*))
    };
}

/// `eprintln!` through [`note`]: never panics.
macro_rules! noteln {
    ($($t:tt)*) => {
        crate::streams::note(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `eprint!` through [`note`].
macro_rules! notep {
    ($($t:tt)*) => {
        crate::streams::note(format_args!($($t)*))
    };
}
