//! Flag values `regress` and `calibrate` share: on/off switches, and the
//! function and mutation sets (parsed by the library, said with the flag).

use anyhow::Result;
use clap::ValueEnum;
use gpcal_evolve::Mutation;
use gpcal_vm::Op;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

impl OnOff {
    pub fn on(self) -> bool {
        self == OnOff::On
    }
}

/// `--mutations`'s default: every mutation.
pub const ALL_MUTATIONS: &str = "subtree,point,hoist,insert,remove,constant";

/// `--functions` as the engine's function set.
pub fn functions(names: &[String]) -> Result<Vec<Op>> {
    Op::parse_functions(names.iter().map(String::as_str))
        .map_err(|e| anyhow::anyhow!("--functions: {e}"))
}

/// `--mutations` as the engine's set.
pub fn mutations(names: &[String]) -> Result<Vec<Mutation>> {
    Mutation::parse_set(names.iter().map(String::as_str))
        .map_err(|e| anyhow::anyhow!("--mutations: {e}"))
}
