//! # The `rademacher` command line
//!
//! A thin layer over the library: clap parses, the library validates and computes, and every
//! error is printed as one line with a non-zero exit. Standard output is written with
//! `out!`, whose write errors are returned, so a reader that closes the pipe early
//! (`rademacher plan --json - | head`) ends the run quietly instead of panicking.

/// `println!` that returns its write error (with `?`) instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?
    }};
}

mod args;
mod bound;
mod estimate;
mod figure;
mod instance;
mod merge;
pub(crate) mod plan;
mod plan_summary;
mod run_args;
mod trees;
mod validate;

use clap::{Parser, Subcommand};

/// Empirical Rademacher complexity of factored OO-POMDP policy-tree classes (OO-POMCP analysis).
#[derive(Debug, Parser)]
#[command(name = "rademacher", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Memory ceiling in GiB: a run whose estimated memory is above it is refused before it
    /// starts [default: the smaller of the available memory and 8; never above the process's
    /// own limit, ulimit -v].
    #[arg(long, global = true, value_name = "GIB", value_parser = args::number, allow_negative_numbers = true)]
    pub max_memory: Option<f64>,
    /// Time ceiling in hours: a run whose estimated time (on a machine 2x this project's
    /// reference one) is above it is refused before it starts [default: 24].
    #[arg(long, global = true, value_name = "H", value_parser = args::number, allow_negative_numbers = true)]
    pub max_hours: Option<f64>,
}

/// Shown under every long-running subcommand's `--help`.
const LIMITS_HELP: &str = "Size ceilings: every size flag (samples, sign draws, trees, instances, horizons, trials, \
particles, transforms, simulations, steps, depth, time, n, map cells, and the same fields of a figure \
definition) is bounded by --max-memory (default: the smaller of the available memory and 8 GiB) and \
--max-hours (default 24): a run whose estimated memory or time is above either is refused before it \
starts, in one line naming the flag, the estimate and the ceiling. See the book, docs/src/cli.md, \"Outputs, records read back, and size ceilings\".";

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Estimate the empirical Rademacher complexity of M_C's policy-tree classes, per factorisation and horizon, on the toy, Rock Sample, a --model table or a .pomdp file.
    #[command(after_help = LIMITS_HELP)]
    Estimate(estimate::EstimateArgs),
    /// Run a figure's experiment (analysis/NAME.json) and draw figures/NAME.png and .svg.
    #[command(after_help = LIMITS_HELP)]
    Figure(figure::FigureArgs),
    /// Plan with POMCP, OO-POMCP, DESPOT (AR-DESPOT), OO-DESPOT or FV-POMCP on Tiger, Rock Sample, Joint Rock Sample, CDAP, MOS, a --model table or a .pomdp file.
    #[command(after_help = LIMITS_HELP)]
    Plan(plan::PlanArgs),
    /// Generate a toy instance from a seed and write it as JSON.
    Instance(instance::InstanceArgs),
    /// Theorem 1's bound: Eq. 7, the per-factor form (neither valid for M_C's class), the valid joint-class forms (--joint), and the inversion for n.
    #[command(after_help = LIMITS_HELP)]
    Bound(bound::BoundArgs),
    /// Check Theorem 1's bounds against the exact uniform deviation over many trials.
    #[command(after_help = LIMITS_HELP)]
    Validate(validate::ValidateArgs),
    /// Join the shard records (--shard I/N) of one run into the record the unsharded run writes.
    Merge(merge::MergeArgs),
    /// Count the policy trees of each factor of M_C (exactly where the count fits, and as log10).
    Trees(trees::TreesArgs),
}

/// Parse `std::env::args`, run, and return the process exit code.
pub fn main_exit_code() -> i32 {
    ignore_file_size_signal();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    2
                } else {
                    0
                };
            }
            eprintln!("{}", usage_line(&e));
            return 2;
        }
    };
    match run(cli) {
        Ok(()) => 0,
        // The reader has all it wanted; nothing is wrong with the run.
        Err(e) if is_broken_pipe(&e) => 0,
        Err(e) => {
            eprintln!("error: {e:#}");
            1
        }
    }
}

/// A clap error as the one line the CLI prints.
fn usage_line(e: &clap::Error) -> String {
    let line = one_line(&e.to_string());
    // For an enum argument, clap lists the allowed values on a later line: keep them.
    use clap::error::{ContextKind, ContextValue};
    match e.get(ContextKind::ValidValue) {
        Some(ContextValue::Strings(v)) if !v.is_empty() => {
            format!("{line} (allowed: {})", v.join(", "))
        }
        _ => line,
    }
}

/// Why [`record`] failed, with the one line the CLI prints (without its `error: `).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CliError {
    /// An argument the command does not have (the CLI's exit code 2).
    UnknownArgument(String),
    /// An argument or value the parser refuses, or help asked for (exit code 2).
    Usage(String),
    /// The run refused its input or failed (exit code 1).
    Run(String),
    /// [`crate::limits::interrupt`] stopped the run.
    Interrupted(String),
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (Self::UnknownArgument(m) | Self::Usage(m) | Self::Run(m) | Self::Interrupted(m)) =
            self;
        f.write_str(m)
    }
}

/// Run the command line `args` (without the program name; `--json -` among them) and return
/// what it writes to standard output, the record, as bytes: the same bytes the CLI prints.
/// The Python package calls this, so that its records are the CLI's.
pub fn record<I, S>(args: I) -> Result<Vec<u8>, CliError>
where
    I: IntoIterator<Item = S>,
    S: Into<std::ffi::OsString> + Clone,
{
    use clap::error::ErrorKind;
    let argv = std::iter::once(std::ffi::OsString::from("rademacher"))
        .chain(args.into_iter().map(Into::into));
    let cli = Cli::try_parse_from(argv).map_err(|e| {
        let line = usage_line(&e);
        let line = line.strip_prefix("error: ").unwrap_or(&line).to_string();
        match e.kind() {
            ErrorKind::UnknownArgument => CliError::UnknownArgument(line),
            _ => CliError::Usage(line),
        }
    })?;
    let (result, bytes) = crate::io::write::captured(|| run(cli));
    match result {
        Ok(()) => Ok(bytes),
        Err(e) if crate::limits::is_interrupt(&e) => Err(CliError::Interrupted(format!("{e:#}"))),
        Err(e) => Err(CliError::Run(format!("{e:#}"))),
    }
}

/// clap's message as one line: its first line, and when that ends in a colon (the missing
/// required arguments), the items listed below it, up to the usage.
fn one_line(text: &str) -> String {
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"));
    let first = lines.next().unwrap_or("invalid arguments").to_string();
    if !first.ends_with(':') {
        return first;
    }
    let items: Vec<&str> = lines.collect();
    format!("{first} {}", items.join(", "))
}

/// Whether `e` is a write to a pipe whose reader has gone.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    let broken = |io: &std::io::Error| io.kind() == std::io::ErrorKind::BrokenPipe;
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some_and(broken)
            || matches!(c.downcast_ref::<crate::error::Error>(),
                        Some(crate::error::Error::Io { cause, .. }) if broken(cause))
    })
}

/// Past a file-size limit (`ulimit -f`) the kernel sends `SIGXFSZ`, whose default action kills
/// the process with no message. Ignored, the write fails with `EFBIG` instead, and the output
/// policy reports it in one line and removes the temporary file.
fn ignore_file_size_signal() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_IGN at start-up, before any thread is
    // spawned, has no memory-safety preconditions.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    crate::limits::Limits::new(cli.max_memory, cli.max_hours)?.install();
    match cli.command {
        Command::Estimate(a) => estimate::run(a),
        Command::Instance(a) => instance::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Bound(a) => bound::run(a),
        Command::Figure(a) => figure::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Trees(a) => trees::run(a),
    }
}
