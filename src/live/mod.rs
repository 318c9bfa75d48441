//! The live view: a Foxglove WebSocket server (the `foxglove` crate) with the planner's
//! channels, for Foxglove or Lichtblick, or any client of the protocol.
//!
//! Channels, all in the map frame: `/map` (the map or costmap), `/q_values` (each held cell's
//! best value), `/tested` (the cells the last episode's deep tests expanded), `/plan` and
//! `/driven` (foxglove.PosesInFrame), `/tf` (the robot's pose, foxglove.FrameTransforms),
//! `/planner_status` and `/episodes` (JSON). Grids are `foxglove.Grid` of RGBA cells, thinned to
//! at most `max_cells` and sent at most `grid_hz` times a second while learning. Each channel's
//! newest message is kept and sent to a client when it subscribes, so a viewer that connects late
//! sees the current state at once.

mod grids;
mod watch;

pub use grids::{held_cells, map_grid, tested_grid, value_grid, LiveFrame, Thinning};
pub use watch::{poses_of, LiveWatch};

use foxglove::messages::{
    FrameTransform, FrameTransforms, Pose, PosesInFrame, Quaternion, Timestamp, Vector3,
};
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, Encode, RawChannel, WebSocketServer, WebSocketServerHandle};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// Where and how the live view is served.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveConfig {
    /// Address to listen on: `127.0.0.1` keeps the view on this machine; `0.0.0.0` opens it to
    /// the network (the protocol has no authentication: a choice for the user to make).
    pub host: String,
    /// TCP port (0: any free port, see [`Live::port`]).
    pub port: u16,
    /// Most grid messages a second per channel while learning (the final state is always sent).
    pub grid_hz: f64,
    /// Most cells a grid message shows; larger maps are thinned.
    pub max_cells: usize,
}

impl Default for LiveConfig {
    fn default() -> Self {
        LiveConfig {
            host: "127.0.0.1".to_string(),
            port: 8765,
            grid_hz: 5.0,
            max_cells: DEFAULT_MAX_CELLS,
        }
    }
}

/// The default cap on a grid message's cells (512 x 512).
pub const DEFAULT_MAX_CELLS: usize = 262_144;

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The port is taken by another program.
    #[error("the live view cannot listen on {host}:{port}: the port is in use")]
    PortInUse {
        /// The address asked for.
        host: String,
        /// The port asked for.
        port: u16,
    },
    /// Any other failure to listen or to start the server.
    #[error("the live view cannot start on {host}:{port}: {message}")]
    Start {
        /// The address asked for.
        host: String,
        /// The port asked for.
        port: u16,
        /// What the server said.
        message: String,
    },
    /// A setting out of range.
    #[error("live view: {0}")]
    Config(String),
}

/// The live view's channels, in the order of [`Live`]'s cache.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topic {
    /// `/map`: the map or costmap.
    Map,
    /// `/q_values`: the value field.
    Values,
    /// `/tested`: the last episode's expanded cells.
    Tested,
    /// `/plan`: the current plan.
    Plan,
    /// `/driven`: where the robot has been.
    Driven,
    /// `/tf`: the robot's pose.
    Tf,
    /// `/planner_status`: the node's status, JSON.
    Status,
    /// `/episodes`: one line per episode, JSON.
    Episodes,
}

const TOPICS: [(Topic, &str); 8] = [
    (Topic::Map, "/map"),
    (Topic::Values, "/q_values"),
    (Topic::Tested, "/tested"),
    (Topic::Plan, "/plan"),
    (Topic::Driven, "/driven"),
    (Topic::Tf, "/tf"),
    (Topic::Status, "/planner_status"),
    (Topic::Episodes, "/episodes"),
];

impl Topic {
    /// The channel's topic name.
    pub fn name(self) -> &'static str {
        TOPICS[self as usize].1
    }
}

/// Each channel's newest message, sent to a client when it subscribes.
struct Shared {
    /// The context binding the channels to the server: they live as long as it does.
    _ctx: Arc<Context>,
    channels: Vec<Arc<RawChannel>>,
    latest: Mutex<Vec<Option<Vec<u8>>>>,
    /// Subscriptions per channel, for [`Live::wait_for_subscriber`].
    subscribers: Vec<AtomicUsize>,
}

impl Shared {
    fn latest(&self) -> std::sync::MutexGuard<'_, Vec<Option<Vec<u8>>>> {
        self.latest.lock().unwrap_or_else(|p| p.into_inner())
    }
}

struct Resend(Arc<Shared>);

fn topic_index(channel: &ChannelView) -> Option<usize> {
    TOPICS.iter().position(|(_, name)| *name == channel.topic())
}

impl ServerListener for Resend {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let Some(i) = topic_index(&channel) else {
            return;
        };
        self.0.subscribers[i].fetch_add(1, Ordering::Relaxed);
        let kept = self.0.latest()[i].clone();
        if let Some(bytes) = kept {
            self.0.channels[i].log_to_sink(&bytes, client.sink_id());
        }
    }

    fn on_unsubscribe(&self, _client: Client, channel: ChannelView) {
        if let Some(i) = topic_index(&channel) {
            let _ = self.0.subscribers[i]
                .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1));
        }
    }
}

/// A running live view.
pub struct Live {
    shared: Arc<Shared>,
    server: Option<WebSocketServerHandle>,
    config: LiveConfig,
    port: u16,
}

fn channel<T: Encode>(ctx: &Arc<Context>, topic: &str) -> Result<Arc<RawChannel>, String> {
    let mut b = ctx
        .channel_builder(topic)
        .message_encoding(T::get_message_encoding());
    if let Some(s) = T::get_schema() {
        b = b.schema(s);
    }
    b.build_raw().map_err(|e| e.to_string())
}

fn json_channel(ctx: &Arc<Context>, topic: &str) -> Result<Arc<RawChannel>, String> {
    ctx.channel_builder(topic)
        .message_encoding("json")
        .build_raw()
        .map_err(|e| e.to_string())
}

impl Live {
    /// Starts the server on its own runtime and advertises the channels; returns once it
    /// listens. For code outside tokio (the command line).
    pub fn start(config: LiveConfig, name: &str) -> Result<Live, LiveError> {
        let (server, shared) = Self::prepare(&config, name)?;
        let handle = server
            .start_blocking()
            .map_err(|e| start_error(&config, e))?;
        Ok(Self::running(config, shared, handle))
    }

    /// [`Live::start`] on the caller's tokio runtime (the node).
    pub async fn start_async(config: LiveConfig, name: &str) -> Result<Live, LiveError> {
        let (server, shared) = Self::prepare(&config, name)?;
        let handle = server
            .tokio_runtime(&tokio::runtime::Handle::current())
            .start()
            .await
            .map_err(|e| start_error(&config, e))?;
        Ok(Self::running(config, shared, handle))
    }

    fn prepare(
        config: &LiveConfig,
        name: &str,
    ) -> Result<(WebSocketServer, Arc<Shared>), LiveError> {
        if !(config.grid_hz > 0.0 && config.grid_hz.is_finite()) {
            return Err(LiveError::Config(format!(
                "the grid rate must be a positive number of messages a second, not {}",
                config.grid_hz
            )));
        }
        if config.max_cells == 0 {
            return Err(LiveError::Config(
                "a grid must show at least one cell".into(),
            ));
        }
        let ctx = Context::new();
        let channels = vec![
            channel::<foxglove::messages::Grid>(&ctx, Topic::Map.name()),
            channel::<foxglove::messages::Grid>(&ctx, Topic::Values.name()),
            channel::<foxglove::messages::Grid>(&ctx, Topic::Tested.name()),
            channel::<PosesInFrame>(&ctx, Topic::Plan.name()),
            channel::<PosesInFrame>(&ctx, Topic::Driven.name()),
            channel::<FrameTransforms>(&ctx, Topic::Tf.name()),
            json_channel(&ctx, Topic::Status.name()),
            json_channel(&ctx, Topic::Episodes.name()),
        ]
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(|message| LiveError::Start {
            host: config.host.clone(),
            port: config.port,
            message,
        })?;
        let shared = Arc::new(Shared {
            latest: Mutex::new(vec![None; channels.len()]),
            subscribers: channels.iter().map(|_| AtomicUsize::new(0)).collect(),
            channels,
            _ctx: Arc::clone(&ctx),
        });
        let listener = Arc::new(Resend(Arc::clone(&shared)));
        let server = WebSocketServer::new()
            .name(name)
            .bind(config.host.clone(), config.port)
            .context(&ctx)
            .listener(listener);
        Ok((server, shared))
    }

    fn running(config: LiveConfig, shared: Arc<Shared>, server: WebSocketServerHandle) -> Live {
        Live {
            shared,
            port: server.port(),
            server: Some(server),
            config,
        }
    }

    /// The port the server listens on (the one given, or the one picked for port 0).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The settings it was started with.
    pub fn config(&self) -> &LiveConfig {
        &self.config
    }

    /// Sends an encoded message on `topic` and keeps it as the channel's newest.
    pub fn send_bytes(&self, topic: Topic, bytes: Vec<u8>) {
        let i = topic as usize;
        self.shared.channels[i].log(&bytes);
        self.shared.latest()[i] = Some(bytes);
    }

    /// Sends a well-known message on `topic`.
    pub fn send<T: Encode>(&self, topic: Topic, msg: &T) {
        let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
        if msg.encode(&mut buf).is_ok() {
            self.send_bytes(topic, buf);
        }
    }

    /// Sends a JSON message on `topic`.
    pub fn send_json(&self, topic: Topic, value: &impl serde::Serialize) {
        if let Ok(bytes) = serde_json::to_vec(value) {
            self.send_bytes(topic, bytes);
        }
    }

    /// Sends `poses` (x, y, yaw) as a path on `topic` (`/plan` or `/driven`).
    pub fn send_poses(&self, topic: Topic, frame: &LiveFrame, poses: &[(f64, f64, f64)]) {
        let msg = PosesInFrame {
            timestamp: Some(Timestamp::now()),
            frame_id: frame.frame_id.clone(),
            poses: poses.iter().map(|&(x, y, yaw)| pose(x, y, yaw)).collect(),
        };
        self.send(topic, &msg);
    }

    /// Sends the robot's pose as the transform from the map frame to `child`.
    pub fn send_robot(&self, frame: &LiveFrame, child: &str, (x, y, yaw): (f64, f64, f64)) {
        let p = pose(x, y, yaw);
        let msg = FrameTransforms {
            transforms: vec![FrameTransform {
                timestamp: Some(Timestamp::now()),
                parent_frame_id: frame.frame_id.clone(),
                child_frame_id: child.to_string(),
                translation: p.position,
                rotation: p.orientation,
            }],
        };
        self.send(Topic::Tf, &msg);
    }

    /// Clients subscribed to `topic` now.
    pub fn subscribers(&self, topic: Topic) -> usize {
        self.shared.subscribers[topic as usize].load(Ordering::Relaxed)
    }

    /// Waits up to `timeout` for a client to subscribe to `topic` (blocking; for the command
    /// line, which learns once a viewer watches). Whether one did.
    pub fn wait_for_subscriber(&self, topic: Topic, timeout: std::time::Duration) -> bool {
        let deadline = std::time::Instant::now() + timeout;
        while self.subscribers(topic) == 0 {
            if std::time::Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        true
    }
}

fn pose(x: f64, y: f64, yaw: f64) -> Pose {
    Pose {
        position: Some(Vector3 { x, y, z: 0.0 }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: (yaw / 2.0).sin(),
            w: (yaw / 2.0).cos(),
        }),
    }
}

fn start_error(config: &LiveConfig, e: foxglove::FoxgloveError) -> LiveError {
    match &e {
        foxglove::FoxgloveError::Bind(io) if io.kind() == std::io::ErrorKind::AddrInUse => {
            LiveError::PortInUse {
                host: config.host.clone(),
                port: config.port,
            }
        }
        _ => LiveError::Start {
            host: config.host.clone(),
            port: config.port,
            message: e.to_string(),
        },
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            let shutdown = server.stop();
            // Inside a runtime (the node) the server's tasks end with it; outside, wait for
            // the clients to be closed cleanly.
            if tokio::runtime::Handle::try_current().is_err() {
                shutdown.wait_blocking();
            }
        }
    }
}
