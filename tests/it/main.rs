//! Integration tests: golden values from docs/model.md, invariants, and the CLI
//! run on the shipped files.

mod alloc;
mod bad_inputs;
mod balance;
mod cli;
mod common;
mod conventional;
mod depletion;
mod docs;
mod edges;
mod electric;
mod files;
mod fit;
mod help;
mod hybrid;
mod kinematics_props;
mod library;
mod maps;
mod merge;
mod mutated_inputs;
mod outputs;
mod plots;
mod procedures;
mod readme;
mod reference;
mod report;
mod seams;
mod signals;
mod slurm;
mod sweep;
mod wheels_golden;
