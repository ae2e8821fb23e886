//! Loading a mission file, in three steps, each with its own errors, all reported together as
//! `FILE:LINE:COLUMN: message` ([`diagnostic`]): [`parse`] (YAML, kept located by [`yaml`], →
//! the [`format`] types, includes resolved), [`check`] (structure: targets, reachability,
//! names) and [`build`] (behaviours from the [`registry`], filled by the [`catalog`];
//! transitions for every outcome; the core's containers and key checks). [`load::load`] does
//! all three. [`schema`] is the mission files' JSON Schema, [`wagon`] what a mission asks of
//! the tool wagon.

pub mod build;
pub mod catalog;
pub mod check;
pub mod diagnostic;
pub mod format;
pub mod load;
pub mod parse;
pub mod registry;
pub mod schema;
pub mod wagon;
pub mod yaml;
