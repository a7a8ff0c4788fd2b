//! Workspace-level integration and property tests (one binary, modules named by behaviour).

mod suite;
