//! `is_path_valid` (`nav2_msgs/srv/IsPathValid`), as Nav2's planner_server answers it: is the
//! path still free on the current map or costmap from the pose nearest the robot on
//! (`core::validity`)?

use super::fleet::Robot;
use super::state::{FramedPose, NodeState};
use crate::core::validity::{invalid_poses, ValidityQuery};
use crate::ros::msgs::nav2_msgs::{IsPathValidRequest, IsPathValidResponse};

impl NodeState {
    /// The answer to `req`; no map, or an empty path, is not valid (as Nav2 answers an empty
    /// one). A pose whose frame cannot be transformed counts as off the map.
    pub(super) fn is_path_valid(
        &self,
        req: &IsPathValidRequest,
        robot: &Robot,
    ) -> IsPathValidResponse {
        let invalid = |why: &str| {
            let what = robot.relative("is_path_valid");
            self.log.warn(&format!("{what}: {why}; not valid"));
            IsPathValidResponse {
                is_valid: false,
                invalid_pose_indices: Vec::new(),
            }
        };
        let Some(map) = &self.map else {
            return invalid("no map received yet");
        };
        if req.path.poses.is_empty() {
            return invalid("the path is empty");
        }
        let points: Vec<Option<(f64, f64)>> = req
            .path
            .poses
            .iter()
            .map(|p| {
                let mut pose = FramedPose::of(p);
                if pose.frame.is_empty() {
                    pose.frame = req.path.header.frame_id.trim_start_matches('/').to_string();
                }
                self.to_global(&pose).ok().map(|(x, y, _)| (x, y))
            })
            .collect();
        // Poses already passed are not checked: from the one nearest the robot, when known.
        let from = self.robot_start_of(robot).ok().map_or(0, |(rx, ry)| {
            let d =
                |p: &Option<(f64, f64)>| p.map_or(f64::INFINITY, |(x, y)| (x - rx).hypot(y - ry));
            (0..points.len())
                .min_by(|&a, &b| d(&points[a]).total_cmp(&d(&points[b])))
                .unwrap_or(0)
        });
        let cells: Vec<_> = points
            .iter()
            .map(|p| p.and_then(|(x, y)| map.frame.cell_of(x, y)))
            .collect();
        let query = ValidityQuery {
            max_cost: req.max_cost,
            unknown_is_obstacle: req.consider_unknown_as_obstacle,
        };
        let bad = invalid_poses(&map.occupancy, &map.grid, &cells, from, query);
        IsPathValidResponse {
            is_valid: bad.is_empty(),
            invalid_pose_indices: bad.into_iter().map(|i| i as i32).collect(),
        }
    }
}
