//! Writes the synthetic dyno data of `scenarios/dyno/` (see its README and
//! `qcar_fit::synth::shipped`): the shipped `hard` twin-tube tuning on a dyno, five sine
//! tests and a peak table, with noise.
//!
//! `cargo run --release -p qcar --example synth_dyno -- scenarios/dyno`

use std::path::{Path, PathBuf};

use anyhow::Result;

fn main() -> Result<()> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "scenarios/dyno".into()),
    );
    std::fs::create_dir_all(&out)?;
    let hard = qcar_core::formats::damper_file::resolve(
        &qcar_core::formats::files::Files::new(),
        Some(Path::new("scenarios/dampers/hard.json")),
        &[],
    )?;
    for (name, text) in qcar_fit::synth::shipped(&hard)? {
        let path = out.join(name);
        std::fs::write(&path, &text)?;
        println!("{}: {} lines", path.display(), text.lines().count());
    }
    Ok(())
}
