//! The core's integration tests: every shipped scenario loads and runs, the scenario format
//! and its schema, and the metrics of the linear quarter car against its frequency response.

mod iso_road_response;
mod map_damper;
mod scenarios;
