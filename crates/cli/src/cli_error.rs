//! How the mfprc binaries end: one clear line on stderr for a user error (whatever
//! `RUST_BACKTRACE` says: backtraces are for panics, which keep the default hook) and an
//! exit code a script can test (the table in `mfprc_client::exit`).

use std::process::ExitCode;

pub use mfprc_client::exit::{EXIT_ERROR, Exit};

/// Prints `result`'s error as `error: ...` (its causes joined by `: `) and picks the code.
pub fn finish(result: anyhow::Result<()>) -> ExitCode {
    ExitCode::from(report(result))
}

/// [`finish`] as a number (0 on success), for a caller that is not `main`: the Python
/// package's `mfprc` command.
pub fn report(result: anyhow::Result<()>) -> u8 {
    match result {
        Ok(()) => 0,
        Err(e) => {
            let code = e.downcast_ref::<Exit>().map_or(EXIT_ERROR, |x| x.code);
            eprintln!("error: {e:#}");
            code
        }
    }
}
