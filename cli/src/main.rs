//! The `armctl` command line: parses, calls the library, prints.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
