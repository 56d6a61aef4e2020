//! `mfprc-worker`: a thin shell over `mfprc_cli::worker_daemon`.

fn main() -> std::process::ExitCode {
    mfprc_cli::worker_daemon::main()
}
