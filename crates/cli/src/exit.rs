//! The program's exit statuses (README, `microcolony --help`): 0 done; 2 a configuration or
//! usage error (nothing was run); 3 a numerical failure (the run's files are written, nothing
//! in them is a result); 4 an I/O failure (an output folder that cannot be written, a
//! checkpoint that cannot be read or written); 130 interrupted (SIGINT or SIGTERM: a
//! checkpoint was written, `microcolony resume OUT` goes on).

pub const CONFIGURATION: i32 = 2;
pub const NUMERICAL_FAILURE: i32 = 3;
pub const IO_FAILURE: i32 = 4;
pub const INTERRUPTED: i32 = 130;

/// The table `--help` prints.
pub const HELP: &str = "Exit status: 0 done; 2 configuration or usage error (nothing run); 3 numerical failure (files written, no result); 4 I/O failure (output folder or checkpoint); 130 interrupted by SIGINT/SIGTERM (a checkpoint was written: `microcolony resume OUT` continues).";

/// An error of reading or writing the program's files: exit status [`IO_FAILURE`].
#[derive(Debug)]
pub struct IoFailure(pub String);

impl std::fmt::Display for IoFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for IoFailure {}

/// A run that stopped as a numerical failure: exit status [`NUMERICAL_FAILURE`].
#[derive(Debug)]
pub struct NumericalFailure(pub String);

impl std::fmt::Display for NumericalFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NumericalFailure {}

/// A run stopped by SIGINT or SIGTERM: exit status [`INTERRUPTED`].
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// The exit status of an error.
pub fn status_of(e: &anyhow::Error) -> i32 {
    if e.downcast_ref::<NumericalFailure>().is_some() {
        NUMERICAL_FAILURE
    } else if e.downcast_ref::<Interrupted>().is_some() {
        INTERRUPTED
    } else if e.downcast_ref::<IoFailure>().is_some() {
        IO_FAILURE
    } else {
        CONFIGURATION
    }
}
