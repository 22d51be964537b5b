//! The improvement phase's order of trips for the tour planner: a short open path through
//! every viewing pose still to visit, from the robot, of which the first is the next trip.
//! The paper's phase goes to the closest viewing pose each time; over 70-100 trips on a
//! 1,000 m² floor that greedy order leaves objects behind and comes back for them, as the
//! greedy exploration did (docs/engine.md, "The improvement phase").

use drivers::Pose2;

use super::Engine;
use crate::decision::improve::ViewingPose;
use crate::decision::tour::open_path;

impl Engine {
    /// Index into `views` of the next trip: the first stop of a short open path through them
    /// all, over path distances (the robot's exact travel, the costmap's coarse copy between
    /// poses). `None` where there is no order to find (fewer than three poses) or the robot
    /// stands outside the map.
    pub(super) fn first_on_visit_tour(
        &mut self,
        pose: &Pose2,
        views: &[ViewingPose],
    ) -> Option<usize> {
        if views.len() < 3 {
            return None;
        }
        let costmap = &self.scratch.costmap;
        let g = *costmap.geometry();
        let robot = g.index(g.cell_of(pose.position()))?;
        let viewpoints: Vec<Option<usize>> = views
            .iter()
            .map(|v| g.index(g.cell_of(v.pose.position())))
            .collect();
        let global = &mut self.scratch.global;
        global.coarse.update(costmap);
        global
            .region_distances
            .compute(&global.coarse, robot, &viewpoints);
        let between = &global.region_distances;
        let d = |from: Option<usize>, to: usize| match from {
            None => views[to].travel_m,
            Some(a) => {
                let coarse = between.between(a + 1, to + 1);
                // Both are reached from the robot: through it at worst (a link the coarse
                // copy missed).
                if coarse.is_finite() {
                    coarse
                } else {
                    views[a].travel_m + views[to].travel_m
                }
            }
        };
        open_path(views.len(), &d).first().copied()
    }
}
