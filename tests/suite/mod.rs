//! Test modules.

mod closed_forms;
mod discrete;
mod fang;
mod grip;
mod hetero;
mod hetero_gait;
mod hetero_nonlinear;
mod hetero_symmetry;
mod loads;
mod nonlinear;
mod optim;
mod periodic;
mod structured;
mod symmetry;
