//! What a run leaves on disk: checkpoints (exact resume), the settings a
//! checkpoint must agree with, an island run's checkpoints, and the
//! regression model file.

pub mod checkpoint;
pub mod islands_file;
pub mod model_file;
pub mod run_settings;
