//! `qcar`: quarter-car suspension simulator with a physics-based twin-tube damper. The
//! command line ([`cli`]) on top of the `qcar` library.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
