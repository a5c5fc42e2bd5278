//! Integration tests: golden values from MODEL.md, invariants, and the CLI
//! run on the shipped files.

mod alloc;
mod cli;
mod common;
mod conventional;
mod electric;
mod files;
mod fit;
mod hybrid;
mod kinematics_props;
mod maps;
mod sweep;
mod wheels_golden;
