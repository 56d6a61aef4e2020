//! `cli_main`: the whole `mfprc` command line inside the extension, for `python -m mfprc` and
//! the `mfprc` script the package installs (and `mfprc.cli`, which runs it in a child
//! process). The same parser and commands as the binary, the same output and exit codes.

use clap::Parser;
use mfprc_cli::app::{Cli, run};
use mfprc_cli::cli_error::report;
use pyo3::prelude::*;

/// Runs `mfprc ARGS` in this process; answers the exit code the binary would exit with.
/// The GIL is released while it runs; a child process stopped by its parent is how Ctrl-C
/// reaches it (`mfprc.cli`), since the commands have no stop of their own.
#[pyfunction]
pub fn cli_main(py: Python<'_>, args: Vec<String>) -> u8 {
    let argv = std::iter::once("mfprc".to_string()).chain(args);
    let cli = match Cli::try_parse_from(argv) {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version are printed to stdout with status 0, errors to stderr with 2.
            let _ = e.print();
            return u8::try_from(e.exit_code()).unwrap_or(2);
        }
    };
    py.detach(|| report(run(cli)))
}
