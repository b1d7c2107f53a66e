//! The `rademacher` command line. The library (`rademacher`) does the work, its command-line
//! layer included ([`rademacher::cli`]): this binary runs it and sets the exit code.

fn main() {
    std::process::exit(rademacher::cli::main_exit_code());
}
