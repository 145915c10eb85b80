//! gpcal-kinematics's integration tests, one binary (each file a module: one link, one run).

mod description_round_trip;
mod fuzz_corpus;
mod inverse;
mod jacobian;
mod reference_fk;
mod urdf;
