//! Test modules.

mod closed_forms;
mod discrete;
mod optim;
mod periodic;
mod structured;
mod symmetry;
