//! The `rio` command's library: the radar-inertial simulator (and later the command's parts).

pub mod sim;
