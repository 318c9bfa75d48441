//! The bond to a lifecycle manager, as bondcpp keeps it for a Nav2 server (`nav2_util`'s
//! `LifecycleNode::createBond`): from activate to deactivate the node sends `bond/msg/Status`
//! on `bond` with `id` = its name, its own `instance_id` and `active: true` every
//! `bond_heartbeat_period`; the manager's heartbeats (same id, another instance) form the bond.
//! Breaking it (deactivate, shutdown, exit) sends `active: false` a few times at bondcpp's
//! dead-publish period; when the manager breaks it first, one `active: false` acknowledges it at
//! once, as bondcpp's `sisterDiedFirst` does. The node does not act on the manager's silence:
//! the manager is the one that resets its servers.

use super::state::Logger;
use crate::ros::msgs::bond::Status;
use crate::ros::msgs::std_msgs::Header;
use ros2_client::Publisher;
use std::sync::Arc;
use std::time::Duration;

/// bondcpp's `heartbeat_timeout` for servers (`nav2_util` sets 4.0 s), sent in each status.
const HEARTBEAT_TIMEOUT_S: f32 = 4.0;
/// bond's `DEAD_PUBLISH_PERIOD`.
const DEAD_PUBLISH_PERIOD: Duration = Duration::from_millis(50);
/// How many `active: false` a break sends.
const DEATH_NOTICES: usize = 5;

/// Where the bond is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Not started (not ACTIVE, or no period).
    Idle,
    /// Heartbeats go out; the manager has not been heard.
    WaitingForSister,
    /// Both sides heard.
    Alive,
    /// The manager broke it; nothing more is sent until the next activate.
    Broken,
}

/// One side of the bond.
pub(super) struct Bond {
    publisher: Arc<Publisher<Status>>,
    id: String,
    instance_id: String,
    period: f64,
    phase: Phase,
    heartbeat: Option<tokio::task::JoinHandle<()>>,
    log: Logger,
}

/// A random UUID (version 4), as bondcpp makes its instance ids.
fn random_uuid() -> String {
    let mut b: [u8; 16] = rand::random();
    b[6] = (b[6] & 0x0f) | 0x40;
    b[8] = (b[8] & 0x3f) | 0x80;
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

impl Bond {
    /// A bond named `id` (the node's name) sending every `period` seconds once started.
    pub(super) fn new(publisher: Publisher<Status>, id: &str, period: f64, log: Logger) -> Self {
        Bond {
            publisher: Arc::new(publisher),
            id: id.to_string(),
            instance_id: random_uuid(),
            period,
            phase: Phase::Idle,
            heartbeat: None,
            log,
        }
    }

    fn status(&self, active: bool) -> Status {
        Status {
            header: Header {
                stamp: super::state::wall_time(),
                frame_id: String::new(),
            },
            id: self.id.clone(),
            instance_id: self.instance_id.clone(),
            active,
            heartbeat_timeout: HEARTBEAT_TIMEOUT_S,
            heartbeat_period: self.period as f32,
        }
    }

    /// Starts the heartbeats (activate); nothing when the period is 0.
    pub(super) fn start(&mut self) {
        if self.period <= 0.0 || matches!(self.phase, Phase::WaitingForSister | Phase::Alive) {
            return;
        }
        self.log.info(&format!(
            "bond '{}': heartbeats every {} s",
            self.id, self.period
        ));
        self.phase = Phase::WaitingForSister;
        let publisher = Arc::clone(&self.publisher);
        let alive = self.status(true);
        let period = Duration::from_secs_f64(self.period.clamp(0.001, 3600.0));
        self.heartbeat = Some(tokio::spawn(async move {
            let mut tick = tokio::time::interval(period);
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tick.tick().await;
                let mut msg = alive.clone();
                msg.header.stamp = super::state::wall_time();
                let _ = publisher.async_publish(msg).await;
            }
        }));
    }

    fn stop_heartbeats(&mut self) {
        if let Some(task) = self.heartbeat.take() {
            task.abort();
        }
    }

    /// Breaks the bond (deactivate, shutdown, exit): the manager is told a few times.
    pub(super) async fn stop(&mut self) {
        let was = self.phase;
        self.stop_heartbeats();
        self.phase = Phase::Idle;
        if !matches!(was, Phase::WaitingForSister | Phase::Alive) {
            return;
        }
        self.log.info(&format!("bond '{}': broken", self.id));
        for i in 0..DEATH_NOTICES {
            if i > 0 {
                tokio::time::sleep(DEAD_PUBLISH_PERIOD).await;
            }
            let _ = self.publisher.async_publish(self.status(false)).await;
        }
    }

    /// A status from the `bond` topic: the manager's heartbeat or its break.
    pub(super) async fn on_status(&mut self, msg: &Status) {
        if msg.id != self.id || msg.instance_id == self.instance_id {
            return;
        }
        match (self.phase, msg.active) {
            (Phase::WaitingForSister, true) => {
                self.phase = Phase::Alive;
                self.log.info(&format!(
                    "bond '{}': formed with the lifecycle manager",
                    self.id
                ));
            }
            (Phase::WaitingForSister | Phase::Alive, false) => {
                self.stop_heartbeats();
                self.phase = Phase::Broken;
                self.log.warn(&format!(
                    "bond '{}': broken by the lifecycle manager",
                    self.id
                ));
                let _ = self.publisher.async_publish(self.status(false)).await;
            }
            _ => {}
        }
    }
}

impl Drop for Bond {
    fn drop(&mut self) {
        self.stop_heartbeats();
    }
}

#[cfg(test)]
mod tests {
    use super::random_uuid;

    #[test]
    fn instance_ids_are_version_4_uuids_and_differ() {
        let a = random_uuid();
        let parts: Vec<&str> = a.split('-').collect();
        let lens: Vec<usize> = parts.iter().map(|p| p.len()).collect();
        assert_eq!(lens, vec![8, 4, 4, 4, 12], "{a}");
        assert!(parts[2].starts_with('4'), "{a}");
        assert_ne!(a, random_uuid());
    }
}
