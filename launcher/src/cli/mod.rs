//! The launcher's commands: `vctp run`, `vctp demo`, `vctp goal` and `vctp status`
//! (their clap `Args` and `run`), and the Foxglove flags run and demo share.

pub mod demo;
pub mod goal;
pub mod run;
pub mod status;
pub mod viewer_args;
