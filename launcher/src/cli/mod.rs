//! The launcher's commands: `vctp run` and `vctp demo` (their clap `Args` and
//! `run`), and the Foxglove flags they share.

pub mod demo;
pub mod goal;
pub mod run;
pub mod viewer_args;
