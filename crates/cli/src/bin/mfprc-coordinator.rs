//! `mfprc-coordinator`: a thin shell over `mfprc_cli::coordinator_daemon`.

fn main() -> std::process::ExitCode {
    mfprc_cli::coordinator_daemon::main()
}
