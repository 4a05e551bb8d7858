//! Cross-crate integration tests: the `qcar` binary end to end, and the paper's claims.

mod batch;
mod cli;
mod faults;
mod fit;
mod fmu;
mod fv;
mod golden;
mod hostile_input;
mod mcap;
mod outputs;
mod paper_claims;
mod response;
mod signals;
mod tune;
mod tune_slurm;
mod util;
mod viewers;
