//! Empty: it exists so the build dependency in Cargo.toml counts (see there).
fn main() {}
