//! The paper's case on the rig (a = 5 cm, f = 2 Hz, 4 cycles): peaks, energy, counts.
//! `cargo run --release -p qcar-damper --example paper_case [exact|regularized] [rtol]`
use damper::rig::{RigSettings, run};
use damper::{OrificeLaw, TwinTube, TwinTubeParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let law = match args.get(1).map(String::as_str) {
        Some("exact") => OrificeLaw::Exact,
        _ => OrificeLaw::default(),
    };
    let rtol: f64 = args.get(2).map_or(Ok(1e-6), |s| s.parse())?;
    let damper = TwinTube::new(TwinTubeParams::paper(), law)?;
    let mut settings = RigSettings::sine(0.05, 2.0, 4);
    settings.solver.rtol = rtol;
    let t = std::time::Instant::now();
    let s = run(&damper, &settings, |_| {})?;
    println!(
        "{law:?} rtol {rtol:e}: {:.3} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    println!("{s:#?}");
    Ok(())
}
