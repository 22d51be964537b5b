//! The Foxglove live view (docs/foxglove.md): the mission in Foxglove's own schemas, so that
//! its 3D panel shows the map, the robot, the objects and the decisions with no extension,
//! and the mission's commands as services.
//!
//! - [`telemetry`]: [`Telemetry`], the channels on one `foxglove::Context` (any sink: the
//!   live server, an MCAP writer), fed with the server's publication; [`feed`] runs it.
//! - The conversions, pure: [`grid`] (the grids), [`frames`] (frames, pose, laser scan),
//!   [`objects`] (the 95 % ellipses), [`lines`] (trajectory, path), [`decision`]
//!   (candidates, frontiers), [`rooms`], [`log`] (events and status), [`geometry`].
//! - [`services`]: the commands, through the REST handlers; [`server`]: starting it all.

pub mod decision;
pub mod feed;
pub mod frames;
pub mod geometry;
pub mod grid;
pub mod lines;
pub mod log;
pub mod objects;
pub mod rooms;
pub mod server;
pub mod services;
pub mod telemetry;

pub use server::{start, FoxgloveOptions, FoxgloveView};
pub use telemetry::{Telemetry, TimeBase, TOPICS};
