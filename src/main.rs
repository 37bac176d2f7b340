//! The `blastwave` command line (DESIGN 7). The work is in the library; this file only parses
//! arguments, prints, and turns errors into exit codes.

mod cli;
mod setups;

fn main() {
    std::process::exit(cli::main());
}
