//! Planning and navigation: where a circular robot may go ([`costmap`]), how far every cell
//! is ([`travel`], one Dijkstra pass per decision, on a [`bucket_queue`]), the [`path`] there,
//! the [`follower`] that drives it, and the areas where goals failed ([`blacklist`]).

pub mod blacklist;
pub mod bucket_queue;
pub mod coarse_grid;
pub mod coarse_travel;
pub mod costmap;
pub mod dijkstra_queue;
pub mod follower;
pub mod keepout;
pub mod path;
pub mod region_distances;
pub mod straighten;
pub mod travel;
pub mod travel_costs;
