//! `qcar`: quarter-car suspension simulator with a physics-based twin-tube damper.

fn main() -> std::process::ExitCode {
    qcar::cli::main()
}
