//! A user's own mjharness: the built-in controller kinds plus one of the user's
//! (`damped_least_squares.rs`), with every command of `mjharness` (`run`, `suite`, campaigns,
//! shards, `merge`, `slurm`, `bench`, reports).
//!
//! ```sh
//! cargo run --release --example user_controller -- run my-scenario.toml
//! ```
//! where the scenario says `[controller] kind = "damped-least-squares"`.

mod damped_least_squares;

use std::process::ExitCode;

use mjharness::registry::Registry;

fn main() -> ExitCode {
    mjharness::cli::main_with(Registry::builtin().with_controller(damped_least_squares::kind()))
}
