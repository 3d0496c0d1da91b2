//! The commands, a file (or folder) each, and the options that reach them
//! (`args`); what several share lies beside `main.rs`.

pub(crate) mod args;
pub(crate) mod calibrate;
pub(crate) mod check;
pub(crate) mod export;
pub(crate) mod fk;
pub(crate) mod grip;
pub(crate) mod import;
pub(crate) mod man;
pub(crate) mod panel;
pub(crate) mod ports;
pub(crate) mod pose;
pub(crate) mod reach;
pub(crate) mod record;
pub(crate) mod render;
pub(crate) mod replay;
pub(crate) mod scan;
pub(crate) mod serve;
pub(crate) mod servo_tools;
pub(crate) mod servos;
pub(crate) mod setup;
pub(crate) mod sim;
pub(crate) mod solve;
pub(crate) mod teleop;
