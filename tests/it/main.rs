//! Integration tests: golden values from MODEL.md, invariants, and the CLI
//! run on the shipped files.

mod cli;
mod common;
mod conventional;
mod edges;
mod electric;
mod files;
mod hybrid;
mod kinematics_props;
mod plots;
mod report;
mod sweep;
mod wheels_golden;
