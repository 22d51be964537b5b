//! The map's layers and the kernels over them: where cells are ([`geometry`]), the laser's
//! occupancy [`grid`], the camera's [`viewmap`], what a decision knows of each cell
//! ([`cellflags`]), where the robot has been ([`trodden`]), and the ray casts, line of sight, distance transforms and connected
//! components they are built with.

pub mod cellflags;
pub mod changes;
pub mod components;
pub mod distance;
pub mod geometry;
mod graze;
pub mod grid;
pub mod integral;
#[cfg(test)]
pub(crate) mod random_scans;
pub mod raycast;
pub mod trodden;
pub mod viewmap;
pub mod visibility;
pub mod zones;
