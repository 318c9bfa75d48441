//! Map intake: a new `map` replaces the grid, and a change under a held goal starts the replan
//! (formula 5 and the kept table's repair, `core::planner::replan`) or a fresh plan.

use super::state::{JobKind, MapState, NodeState, Publishers};
use crate::core::escape;
use crate::core::grid::change::MapChange;
use crate::core::grid::{CellRect, Grid, GridParams};
use crate::core::kept;
use crate::core::maps::patch::Patch;
use crate::core::maps::OccupancyMap;
use crate::core::path::Path as CellPath;
use crate::core::planner::resolve_escaping;
use crate::core::planner::{Kept, Query};
use crate::ros::convert::{self, MapFrame};
use crate::ros::lifecycle::Primary;
use crate::ros::msgs::map_msgs::OccupancyGridUpdate;
use crate::ros::msgs::nav_msgs::OccupancyGrid;
use crate::ros::msgs::tql_planner::PlannerStatus;
use std::sync::Arc;

impl NodeState {
    /// A full map message, read in place (the node may hold it, [`NodeState::on_map_message`]).
    pub(super) async fn on_map(&mut self, pubs: &Publishers, msg: &OccupancyGrid) {
        let params = self.params();
        let frame_id = msg.header.frame_id.trim_start_matches('/');
        if !frame_id.is_empty() && frame_id != params.global_frame {
            let m = format!(
                "map rejected: frame '{frame_id}' is not global_frame '{}'",
                params.global_frame
            );
            return self.reject(pubs, &m).await;
        }
        if let Err(m) = self.within_cap(msg.info.width, msg.info.height) {
            return self.reject(pubs, &m).await;
        }
        let occupancy = match convert::occupancy_from_msg(msg) {
            Ok(o) => o,
            Err(e) => return self.reject(pubs, &format!("map rejected: {e}")).await,
        };
        self.take_map(pubs, MapFrame::from_info(&msg.info), occupancy)
            .await;
    }

    /// Refuses a map larger than `max_map_cells` before anything is allocated for it.
    pub(super) fn within_cap(&self, width: u32, height: u32) -> Result<(), String> {
        let cells = u64::from(width) * u64::from(height);
        let cap = self.params().max_map_cells.max(1) as u64;
        if cells > cap {
            return Err(format!(
                "map rejected: {width}x{height} = {cells} cells is more than max_map_cells ({cap})"
            ));
        }
        Ok(())
    }

    pub(super) fn build_grid(&self, occupancy: &OccupancyMap) -> Result<Grid, String> {
        let grid = self.unprepared_grid(occupancy)?;
        grid.prepare();
        Ok(grid)
    }

    /// The grid parameters of `occupancy` under the node's settings.
    pub(super) fn grid_params(&self, occupancy: &OccupancyMap) -> GridParams {
        let p = self.params();
        let mut gp = p.settings.grid.clone();
        gp.robot_radius_cells = p.radius_cells(occupancy.resolution);
        gp
    }

    /// The grid of `occupancy` under the node's settings, its move table and labels not built
    /// yet (an update takes them over from the grid before, [`Grid::inherit_derived`]).
    fn unprepared_grid(&self, occupancy: &OccupancyMap) -> Result<Grid, String> {
        occupancy
            .to_grid(&self.grid_params(occupancy))
            .map_err(|e| e.to_string())
    }

    pub(super) async fn take_map(
        &mut self,
        pubs: &Publishers,
        frame: MapFrame,
        occupancy: OccupancyMap,
    ) {
        self.take_map_in(pubs, frame, occupancy, None).await
    }

    /// [`NodeState::take_map`] for a map that differs from the held one only inside `patched`
    /// when that is known (a costmap's patch): the grid and its change are then computed over
    /// the patch alone where they can be ([`Grid::patched`]).
    async fn take_map_in(
        &mut self,
        pubs: &Publishers,
        frame: MapFrame,
        occupancy: OccupancyMap,
        patched: Option<CellRect>,
    ) {
        if let Err(m) = self.within_cap(occupancy.width, occupancy.height) {
            return self.reject(pubs, &m).await;
        }
        let grid_params = self.grid_params(&occupancy);
        let same_geometry = self
            .map
            .as_ref()
            .is_some_and(|m| m.frame.same_geometry(&frame));
        let from_patch = match (&self.map, patched) {
            (Some(old), Some(rect)) if same_geometry && old.grid_params == grid_params => old
                .grid
                .patched(&occupancy.data, &grid_params, rect)
                .ok()
                .flatten(),
            _ => None,
        };
        let (grid, change) = match from_patch {
            Some((grid, change)) => (grid, Some(change)),
            None => {
                let grid = match occupancy.to_grid(&grid_params) {
                    Ok(g) => g,
                    Err(e) => return self.reject(pubs, &format!("map rejected: {e}")).await,
                };
                if same_geometry
                    && self
                        .map
                        .as_ref()
                        .is_some_and(|m| m.occupancy.data == occupancy.data)
                {
                    return; // an unchanged map changes nothing
                }
                let change = match (&self.map, same_geometry) {
                    (Some(old), true) => MapChange::between(&old.grid, &grid).ok(),
                    _ => None,
                };
                (grid, change)
            }
        };
        match (&self.map, &change) {
            (Some(old), Some(change)) => grid.succeed(&old.grid, change),
            _ => grid.prepare(),
        }
        let old_grid = self.map.as_ref().map(|m| Arc::clone(&m.grid));
        let new_obstacles = change.as_ref().map_or(0, |c| c.new_obstacles().len());
        self.log.info(&format!(
            "map {}x{} at {:.4} m/cell ({} free cells){}",
            frame.width,
            frame.height,
            frame.resolution,
            grid.free_count(),
            if same_geometry {
                format!(
                    ", {new_obstacles} new obstacle cells, {} cells changed",
                    change.as_ref().map_or(0, MapChange::len)
                )
            } else {
                String::new()
            }
        ));
        // The goal being learned or held, in world coordinates of the old map.
        let retarget = match (&self.map, same_geometry) {
            (Some(old), false) => self
                .active
                .as_ref()
                .map(|a| (a.query, a.goal_yaw))
                .or(self.plan.as_ref().map(|p| (p.query, p.goal_yaw)))
                .map(|(q, yaw)| (old.frame.centre(q.start), old.frame.centre(q.goal), yaw)),
            _ => None,
        };
        let grid = Arc::new(grid);
        if let Some(live) = &self.live {
            live.on_map(&frame, &grid);
        }
        let received = format!("map {}x{} received", frame.width, frame.height);
        self.map = Some(MapState {
            frame,
            occupancy,
            grid: Arc::clone(&grid),
            grid_params,
        });
        self.map_ready.send_replace(true);
        // The cached goals take the change in; a map of another geometry makes them meaningless.
        if same_geometry {
            let from = old_grid.as_ref().zip(change.as_ref());
            self.cache_take_map(&grid, from);
        } else {
            self.value_cache.clear();
        }
        if self.active.is_none() {
            pubs.status(self.status(PlannerStatus::IDLE, &received))
                .await;
        }
        if !same_geometry {
            // Size, resolution or origin changed: start afresh, with the held goal carried over
            // in world coordinates.
            self.plan = None;
            if let Some((start, goal, yaw)) = retarget {
                // From where the robot is now, when that is known.
                let start = self.robot_start().unwrap_or(start);
                match self.query(start, goal, self.params().goal_tolerance) {
                    Ok(query) => {
                        self.replan_cold(pubs, query, yaw, "map geometry changed")
                            .await
                    }
                    Err(e) => {
                        self.active = None;
                        let m = format!("cannot replan after the map changed: {e}");
                        self.fail(pubs, &m).await;
                    }
                }
            }
            return;
        }
        let r_b = self.params().settings.learning.r_b;
        let (Some(plan), Some(change)) = (self.plan.as_mut(), change) else {
            return;
        };
        // Maps that came while the plan was being made changed nothing in it: the change is
        // taken from the map it was planned on.
        let change = if old_grid
            .as_ref()
            .is_some_and(|o| Arc::ptr_eq(&plan.grid, o))
        {
            change
        } else {
            match MapChange::between(&plan.grid, &grid) {
                Ok(c) => c,
                Err(_) => return,
            }
        };
        // A plan stays optimal when nothing on it got dearer and nothing got cheaper.
        let on_path = plan
            .path
            .windows(2)
            .any(|m| change.touches_move(&grid, m[0], m[1]));
        if !on_path && change.lowered().is_empty() {
            // The layer still takes the change in, or the next replan would read values of a
            // map that is gone; and formula 5 still reaches the kept table's moves into the
            // new obstacles, as a replan would apply it (the next replan's change starts from
            // this map).
            kept::take_in(
                &grid,
                &mut plan.q_table,
                plan.goal_values.as_mut(),
                &change,
                r_b,
            );
            plan.grid = Arc::clone(&grid);
            return;
        }
        // The design's key feature: keep the Q-table (formula 5 on the moves into the new
        // obstacles, the repair of core::repair) and re-learn from where the robot is.
        let (plan_start, goal, yaw) = (plan.query.start, plan.query.goal, plan.goal_yaw);
        // The cache's floor layer when it holds one (with its own table and change), else the
        // held plan's table and layer.
        let kept = match self.floor_kept(goal, &grid) {
            Some(kept) => kept,
            None => {
                let Some(plan) = self.plan.as_mut() else {
                    return;
                };
                Kept {
                    q_table: plan.q_table.clone(),
                    previous: plan.converged.then(|| CellPath::new(plan.path.clone())),
                    change,
                    fresh_work: plan.fresh_work,
                    goal_values: plan.goal_values.take(),
                    layer_change: MapChange::default(),
                }
            }
        };
        let learning = self.params().settings.learning;
        let start = self
            .robot_start()
            .ok()
            .and_then(|(x, y)| self.map.as_ref()?.frame.cell_of(x, y))
            .filter(|c| {
                grid.cell(*c).is_some_and(|id| {
                    !grid.is_blocked(id)
                        || learning.escape_inscribed && escape::may_escape(&grid, id)
                })
            })
            .unwrap_or(plan_start);
        let query = Query { start, goal };
        let changed = kept.change.len();
        self.log.info(&format!(
            "{new_obstacles} new obstacle cells, {changed} cells changed on or near the path: replanning with the kept Q-table"
        ));
        match resolve_escaping(&grid, query, &learning) {
            Ok(_) => {
                self.start_job(
                    query,
                    yaw,
                    JobKind::Replan {
                        new_obstacles,
                        changed,
                    },
                    Some(kept),
                );
                let st = self.status(PlannerStatus::LEARNING, "replanning after a map change");
                pubs.status(st).await;
            }
            Err(e) => {
                self.plan = None;
                let m = format!("replan impossible after the map change: {e}");
                self.fail(pubs, &m).await;
            }
        }
    }

    pub(super) async fn replan_cold(
        &mut self,
        pubs: &Publishers,
        query: Query,
        yaw: f64,
        why: &str,
    ) {
        let Some(map) = &self.map else { return };
        match resolve_escaping(&map.grid, query, &self.params().settings.learning) {
            Ok(_) => {
                self.start_job(query, yaw, JobKind::Goal, None);
                let st = self.status(
                    PlannerStatus::LEARNING,
                    &format!("replanning from scratch: {why}"),
                );
                pubs.status(st).await;
            }
            Err(e) => {
                let m = format!("cannot replan ({why}): {e}");
                self.fail(pubs, &m).await;
            }
        }
    }
}

impl NodeState {
    /// A patch of the map or costmap (`<map_topic>_updates`, map_msgs/OccupancyGridUpdate, as
    /// nav2_costmap_2d publishes it): written into the held map, then taken as a map change
    /// (the replan's transfer starts from it). A patch before any full map, outside the map or
    /// of the wrong size is refused and the grid kept.
    pub(super) async fn on_map_update(&mut self, pubs: &Publishers, msg: OccupancyGridUpdate) {
        let params = self.params();
        let frame_id = msg.header.frame_id.trim_start_matches('/');
        if !frame_id.is_empty() && frame_id != params.global_frame {
            let m = format!(
                "map update rejected: frame '{frame_id}' is not global_frame '{}'",
                params.global_frame
            );
            return self.reject(pubs, &m).await;
        }
        let patch = Patch {
            x: i64::from(msg.x),
            y: i64::from(msg.y),
            width: u64::from(msg.width),
            height: u64::from(msg.height),
            data: &msg.data,
        };
        // The held message follows the patches, so that a configure after a cleanup takes
        // the map as it is now.
        if let Some(held) = &mut self.last_map_msg {
            let mut map = OccupancyMap {
                width: held.info.width,
                height: held.info.height,
                resolution: f64::from(held.info.resolution),
                origin: [0.0; 3],
                data: std::mem::take(&mut held.data),
            };
            let _ = map.apply_patch(&patch);
            held.data = map.data;
        }
        if self.lifecycle.current() != Primary::Inactive
            && self.lifecycle.current() != Primary::Active
        {
            return; // held, as the map is, until configured
        }
        let Some(map) = &self.map else {
            let m = "map update rejected: no full map received yet";
            return self.reject(pubs, m).await;
        };
        let mut occupancy = map.occupancy.clone();
        match occupancy.apply_patch(&patch) {
            Err(e) => {
                self.reject(pubs, &format!("map update rejected: {e}"))
                    .await
            }
            Ok(false) => {}
            Ok(true) => {
                self.log.info(&format!(
                    "map update: {}x{} cells at ({}, {})",
                    msg.width, msg.height, msg.x, msg.y
                ));
                let frame = map.frame.clone();
                let rect = CellRect {
                    x: msg.x.max(0) as u32,
                    y: msg.y.max(0) as u32,
                    width: msg.width,
                    height: msg.height,
                };
                self.take_map_in(pubs, frame, occupancy, Some(rect)).await;
            }
        }
    }
}
