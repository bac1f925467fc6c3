use std::process::ExitCode;

fn main() -> ExitCode {
    mjharness::cli::main()
}
