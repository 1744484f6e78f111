//! The `longwall` command line: the scenario commands (`sim`, `run`, `sweep`, `check`, `preset`,
//! `cleanup`) over the runtime, and the tools (`bench`, `report`) that only this binary links.
//! Module order, top to bottom: [`cli`] → [`sweep`] → the commands ([`sim`], [`run`]) and
//! [`tools`] → [`args`], [`table`], [`progress`].

pub mod args;
pub mod cli;
pub mod controllers;
pub mod entry;
pub mod progress;
pub mod run;
pub mod sim;
pub mod sweep;
pub mod table;
pub mod tools;

pub use entry::main_with;
