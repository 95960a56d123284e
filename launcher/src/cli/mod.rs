//! The launcher's commands: `vctp run`, `vctp demo`, `vctp goal`, `vctp status` and `vctp watch`
//! (their clap `Args` and `run`), and the Foxglove flags run and demo share.

pub mod demo;
pub mod goal;
pub mod run;
pub mod status;
pub mod viewer_args;
pub mod watch;
