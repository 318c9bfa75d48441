//! The `get_plan` service (`nav_msgs/GetPlan`): planned by the same job code as the actions,
//! answered with an empty path when refused or failed (GetPlan has no error field; the reason
//! goes to the log and `planner_status`).

use super::live;
use super::servers::{RobotServers, ServiceRequest};
use super::state::{NodeState, Publishers};
use crate::ros::convert;
use crate::ros::jobs::JobOutput;
use crate::ros::msgs::nav_msgs::{GetPlanRequest, GetPlanResponse, Path};
use ros2_client::service::RmwRequestId;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

impl NodeState {
    /// Answers a `get_plan` request. Before a first map it waits up to `costmap_update_timeout`
    /// (as the actions do), coming back through the robot's requests with `waited` set; a
    /// running plan's cancel flag goes to `cancels`, for shutdown.
    pub(super) async fn on_get_plan(
        &mut self,
        pubs: &Publishers,
        servers: &RobotServers,
        (id, req, waited): (RmwRequestId, GetPlanRequest, bool),
        cancels: &mut Vec<Arc<AtomicBool>>,
    ) {
        let server = &servers.get_plan;
        let what = servers.robot.relative("get_plan");
        let params = self.params();
        let header = self.header(&params.global_frame);
        let wait = params.costmap_update_timeout;
        if self.map.is_none() && !waited && wait > 0.0 && self.not_serving().is_none() {
            let mut ready = self.map_ready.subscribe();
            let back = servers.requests.clone();
            tokio::spawn(async move {
                let limit = std::time::Duration::from_secs_f64(wait);
                let _ = tokio::time::timeout(limit, ready.wait_for(|&r| r)).await;
                let _ = back.send(ServiceRequest::GetPlan {
                    id,
                    req,
                    waited: true,
                });
            });
            return;
        }
        let query = match self.not_serving() {
            Some(why) => Err(why),
            None if waited && self.map.is_none() => {
                Err("costmap timed out waiting for update".to_string())
            }
            None => self.service_query(&req, &servers.robot),
        };
        let (input, yaw) = match query {
            Ok(q) => q,
            Err(e) => {
                self.reject(pubs, &format!("{what} rejected: {e}")).await;
                let plan = Path {
                    header,
                    poses: Vec::new(),
                };
                if let Err(e) = server
                    .async_send_response(id, GetPlanResponse { plan })
                    .await
                {
                    self.log.warn(&format!("{what} response not sent: {e:?}"));
                }
                return;
            }
        };
        let Some(map) = &self.map else { return };
        let cancel = Arc::new(AtomicBool::new(false));
        cancels.retain(|c| Arc::strong_count(c) > 1);
        cancels.push(Arc::clone(&cancel));
        let frame = map.frame.clone();
        let final_approach = params.use_final_approach_orientation;
        let smoother = params.settings.smoother;
        let server = Arc::clone(server);
        let log = self.log.clone();
        let live = self.live.clone();
        let slots = Arc::clone(&self.plan_slots);
        tokio::spawn(async move {
            let grid = Arc::clone(&input.grid);
            let run = what.clone();
            let out = live::run_job_in_slot(slots, live, run, input, cancel).await;
            let poses = match out {
                Ok(JobOutput {
                    result: Ok(plan), ..
                }) => plan.learning.path.map(|p| {
                    let cells = [p.cells()];
                    let header = header.clone();
                    convert::path_msg(&frame, &grid, &cells, smoother, header, yaw, final_approach)
                        .poses
                }),
                Ok(JobOutput { result: Err(e), .. }) => {
                    log.warn(&format!("{what} failed: {e}"));
                    None
                }
                Err(_) => None,
            };
            let plan = Path {
                header,
                poses: poses.unwrap_or_default(),
            };
            if let Err(e) = server
                .async_send_response(id, GetPlanResponse { plan })
                .await
            {
                log.warn(&format!("{what} response not sent: {e:?}"));
            }
        });
    }
}
