//! How far a run of a map damper went against its table: the lowest and highest damper
//! velocity of the samples beside the table's velocity range, so that a result that leans on
//! the extrapolation beyond the table is visible (a metric and a warning).

use serde::{Deserialize, Serialize};
use vehicle::{Sample, SampleSink};

/// The damper velocities of a run of a damper given by data ([`damper::Damper::velocity_range`])
/// against that data's range (keys carry their units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapRange {
    /// Lowest damper velocity of the samples [m/s] (compression, ≤ 0).
    pub damper_velocity_min_m_s: f64,
    /// Highest damper velocity of the samples [m/s] (rebound, ≥ 0).
    pub damper_velocity_max_m_s: f64,
    /// Lowest velocity of the map's table [m/s]: below it the force is extrapolated.
    pub map_velocity_min_m_s: f64,
    /// Highest velocity of the map's table [m/s]: above it the force is extrapolated.
    pub map_velocity_max_m_s: f64,
}

impl MapRange {
    /// Whether the run left the table (on either side).
    pub fn extrapolated(&self) -> bool {
        self.damper_velocity_min_m_s < self.map_velocity_min_m_s
            || self.damper_velocity_max_m_s > self.map_velocity_max_m_s
    }

    /// The warning of a run that left the table, `None` for one that stayed inside.
    pub fn warning(&self) -> Option<String> {
        self.extrapolated().then(|| {
            format!(
                "the damper velocity went from {:.3} to {:.3} m/s, beyond the map's table \
                 ({} to {} m/s): the force there is extrapolated along the table's end \
                 segments",
                self.damper_velocity_min_m_s,
                self.damper_velocity_max_m_s,
                self.map_velocity_min_m_s,
                self.map_velocity_max_m_s
            )
        })
    }
}

/// Accumulates [`MapRange`] from the samples' damper velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapRangeAccumulator {
    table: (f64, f64),
    min: f64,
    max: f64,
}

impl MapRangeAccumulator {
    /// An accumulator for a table of velocities `table = (v_min, v_max)` [m/s].
    pub fn new(table: (f64, f64)) -> Self {
        Self {
            table,
            min: 0.0,
            max: 0.0,
        }
    }

    /// The range so far (0 before any sample).
    pub fn finish(&self) -> MapRange {
        MapRange {
            damper_velocity_min_m_s: self.min,
            damper_velocity_max_m_s: self.max,
            map_velocity_min_m_s: self.table.0,
            map_velocity_max_m_s: self.table.1,
        }
    }
}

impl SampleSink for MapRangeAccumulator {
    fn push(&mut self, s: &Sample) -> Result<(), vehicle::SinkError> {
        self.min = self.min.min(s.damper_velocity_m_s);
        self.max = self.max.max(s.damper_velocity_m_s);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_beyond_the_table_is_flagged_on_either_side() {
        let mut acc = MapRangeAccumulator::new((-1.0, 1.5));
        let mut s = Sample::default();
        for v in [0.2, -0.8, 1.2] {
            s.damper_velocity_m_s = v;
            acc.push(&s).unwrap();
        }
        assert!(acc.finish().warning().is_none());
        s.damper_velocity_m_s = -1.25;
        acc.push(&s).unwrap();
        let r = acc.finish();
        assert_eq!(
            (r.damper_velocity_min_m_s, r.damper_velocity_max_m_s),
            (-1.25, 1.2)
        );
        let w = r.warning().unwrap();
        assert!(
            w.contains("from -1.250 to 1.200 m/s") && w.contains("(-1 to 1.5 m/s)"),
            "{w}"
        );
    }
}
