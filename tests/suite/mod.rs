//! Test modules.

mod closed_forms;
mod discrete;
mod symmetry;
