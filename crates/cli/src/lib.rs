//! # ddgame-cli — the `ddgame` command line
//!
//! Feedback Nash equilibria of LQ games with unknown dynamics, from offline data.
//!
//! The top of ddgame's data flow: reads a problem file (`ddgame-game`), runs the data layer
//! (`ddgame-hankel`), Algorithm 1 (`ddgame-backward`), the oracle (`ddgame-oracle`) and
//! Algorithm 2 (`ddgame-horizon`), and prints one JSON document per command (interface.md).
//! Bad input exits with status 2, numerical failure with status 1, each with a message on
//! stderr that names the field or argument.

//!
//! The binary is a thin `main` over this library: [`commands`] holds the subcommands and the
//! result documents they print (plain serde types, also used by `ddgame show` and the fuzz
//! targets), [`output`] the JSON and bounded bincode writers; the figures come from
//! `ddgame-figures`, through [`commands::plots`].

#![warn(missing_docs)]

pub mod commands;
pub mod error;
pub mod output;
pub mod table;
