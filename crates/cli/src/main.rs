//! `mfprc`: a thin shell over the `mfprc_cli` library (`app`: the subcommands).

fn main() -> std::process::ExitCode {
    mfprc_cli::app::main()
}
