//! The Foxglove live view (docs/foxglove.md): the mission in Foxglove's own schemas, so that
//! its 3D panel shows the map, the robot, the objects and the decisions with no extension,
//! and the mission's commands as services.
//!
//! - [`telemetry`]: [`Telemetry`], the channels on one `foxglove::Context` (any sink: the
//!   live server, an MCAP writer), fed with the server's publication; [`feed`] runs it;
//!   [`engine_feed`] feeds it from an engine without a server (the headless runner);
//!   [`recorded`]: the same channels into a mission log, stamped in mission time.
//! - The conversions, pure: [`grid`] (the grids), [`frames`] (frames, pose, laser scan),
//!   [`objects`] (the 95 % ellipses), [`lines`] (trajectory, path), [`decision`]
//!   (candidates, frontiers), [`rooms`], [`log`] (events and status), [`geometry`].
//! - [`services`]: the commands, through the REST handlers; [`server`]: starting it all.

pub mod decision;
pub mod engine_feed;
pub mod feed;
pub mod frames;
pub mod geometry;
pub mod grid;
pub mod lines;
pub mod log;
pub mod objects;
pub mod operator;
pub mod recorded;
pub mod rooms;
pub mod server;
pub mod services;
pub mod telemetry;
#[cfg(test)]
mod test_sink;

pub use engine_feed::EngineFeed;
pub use server::{start, FoxgloveOptions, FoxgloveView};
pub use telemetry::{Telemetry, TimeBase, TOPICS};

#[cfg(test)]
mod tests {
    use super::services::Command;
    use super::TOPICS;

    /// The layout in docs/ names only channels and services that exist.
    #[test]
    fn the_shipped_layout_names_real_topics_and_services() {
        let layout: serde_json::Value =
            serde_json::from_str(include_str!("../../../docs/foxglove-layout.json")).unwrap();
        let panels = layout["configById"].as_object().unwrap();
        let topics: Vec<&str> = TOPICS.iter().map(|(t, _)| *t).collect();
        let services: Vec<String> = Command::ALL.iter().map(|c| c.service_name()).collect();
        let mut named = 0;
        for (id, config) in panels {
            if let Some(shown) = config["topics"].as_object() {
                for topic in shown.keys() {
                    assert!(topics.contains(&topic.as_str()), "{id}: {topic}");
                    named += 1;
                }
            }
            if let Some(topic) = config["topicToRender"].as_str() {
                assert!(topics.contains(&topic), "{id}: {topic}");
            }
            if let Some(path) = config["topicPath"].as_str() {
                let topic = path.split('.').next().unwrap_or_default();
                assert!(topics.contains(&topic), "{id}: {path}");
            }
            if let Some(service) = config["serviceName"].as_str() {
                assert!(services.iter().any(|s| s == service), "{id}: {service}");
            }
        }
        // The 3D panel shows every channel but the two logs and `/tf` (which it reads for
        // the frames whatever it shows).
        assert_eq!(named, TOPICS.len() - 3);
    }
}
