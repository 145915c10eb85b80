//! Whether an MPI launcher (`mpirun`, `srun`) started this process, read
//! from what launchers set in the environment, so a build without MPI can
//! still refuse to run the same job on every rank.

/// What MPI launchers set in the processes they start, the rank count first.
const LAUNCHER_VARIABLES: [&str; 4] = [
    "OMPI_COMM_WORLD_SIZE",
    "PMI_SIZE",
    "PMIX_RANK",
    "MPI_LOCALNRANKS",
];

/// Whether an MPI launcher started this process.
#[cfg(feature = "mpi")]
pub fn launched() -> bool {
    LAUNCHER_VARIABLES
        .iter()
        .any(|name| std::env::var_os(name).is_some())
}

/// The rank count an MPI launcher gave this process, if one started it and says.
pub fn launched_ranks() -> Option<usize> {
    LAUNCHER_VARIABLES[..2]
        .iter()
        .find_map(|name| std::env::var(name).ok()?.trim().parse().ok())
}
