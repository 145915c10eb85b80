//! Evolved correction layers: the inputs a program may read (features and
//! geometric sensitivities), the joint targets an inverse layer is fitted to,
//! the GP fitting and selection shared by both forms, and the inverse
//! (per-joint IK) and forward (per-axis pose) corrections.

pub mod blend;
pub mod features;
pub mod gp_fit;
pub mod gp_forward;
pub mod gp_inverse;
pub mod joint_model;
pub mod joint_targets;
pub mod sensitivity;
