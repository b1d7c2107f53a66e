//! The `rademacher` command line. The library (`rademacher`) does the work; this binary parses
//! arguments with clap ([`cli`]), prints tables and one-line errors, and sets the exit code.
//! The CLI is not part of the library's public surface.

mod cli;

fn main() {
    std::process::exit(cli::main_exit_code());
}
