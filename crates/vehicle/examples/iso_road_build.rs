//! Construction time and table size of an ISO 8608 road (class C, seed 1, the ISO band
//! 0.011–2.83 cycles/m): the road of a one-hour drive at 20 m/s by default.
//!
//! `cargo run --release -p qcar-vehicle --example iso_road_build -- [LENGTH_M] [BUILDS]`
//! (defaults 72020 m, 3 builds). Each build is timed (wall clock, the road dropped before the
//! next), so the process's peak RSS is that of one construction:
//! `/usr/bin/time -v target/release/examples/iso_road_build 72020 3` ("Maximum resident set
//! size"; `docs/vehicle.md` quotes the numbers).
use std::time::Instant;

use vehicle::{Iso8608Class, Iso8608Road, Iso8608Spec};

fn main() {
    let mut args = std::env::args().skip(1);
    let length: f64 = args.next().map_or(72_020.0, |a| {
        a.parse().unwrap_or_else(|e| {
            eprintln!("iso_road_build: LENGTH_M {a:?}: {e}");
            std::process::exit(2)
        })
    });
    let builds: usize = args.next().map_or(3, |a| {
        a.parse().unwrap_or_else(|e| {
            eprintln!("iso_road_build: BUILDS {a:?}: {e}");
            std::process::exit(2)
        })
    });
    let spec = Iso8608Spec {
        seed: 1,
        ..Iso8608Spec::new(Iso8608Class::C, length)
    };
    for build in 1..=builds {
        let start = Instant::now();
        let road = match Iso8608Road::new(&spec) {
            Ok(road) => road,
            Err(e) => {
                eprintln!("iso_road_build: {e}");
                std::process::exit(1)
            }
        };
        let seconds = start.elapsed().as_secs_f64();
        let (height, slope) = road.table();
        let bytes = std::mem::size_of_val(height) + std::mem::size_of_val(slope);
        println!(
            "build {build}: {length} m, N = {} cosines, {} points, ds = {:.6} m, table {:.1} MB \
             ({:.0} kB/km), {seconds:.3} s",
            road.components(),
            height.len(),
            road.grid_spacing(),
            bytes as f64 / 1e6,
            bytes as f64 / 1e3 / (length / 1e3)
        );
    }
}
