//! What the command line prints on stdout: summaries (silenced by `-q`) and data (the rows
//! of `taco info`, always printed). A closed stdout (`taco build … | head -1`) is not an
//! error: output stops, the work finishes, the exit code tells how it went.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static QUIET: AtomicBool = AtomicBool::new(false);
static CLOSED: AtomicBool = AtomicBool::new(false);

pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// Writes one line to stdout; a broken pipe ends all further output silently.
pub fn write_line(args: std::fmt::Arguments) -> std::io::Result<()> {
    if CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    match writeln!(std::io::stdout().lock(), "{args}") {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        r => r,
    }
}

/// A summary line on stdout, unless `-q`.
macro_rules! say {
    ($($t:tt)*) => {
        if !$crate::cli::out::quiet() {
            $crate::cli::out::write_line(format_args!($($t)*))?;
        }
    };
}

/// A line of data on stdout, even under `-q`.
macro_rules! data {
    ($($t:tt)*) => {
        $crate::cli::out::write_line(format_args!($($t)*))?
    };
}
