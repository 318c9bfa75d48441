//! `tql_planner_node`: maps and goals in, paths, Q-value markers and status out.
//!
//! One tokio task owns all state and selects over the subscriptions, the `get_plan` service,
//! finished learning jobs and parameter changes. Learning runs on tokio's blocking pool, so the
//! node stays responsive; a new goal cancels the job in progress (the latest goal wins).

use crate::ros::args::{LogLevel, RosArgs};
use crate::ros::convert::{self, MapFrame};
use crate::ros::costmap_raw;
use crate::ros::msgs::bond::Status as BondStatus;
use crate::ros::msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use crate::ros::msgs::map_msgs::OccupancyGridUpdate;
use crate::ros::msgs::nav2_msgs::{Costmap, CostmapUpdate};
use crate::ros::msgs::nav_msgs::OccupancyGrid;
use crate::ros::msgs::rosgraph_msgs::Clock;
use crate::ros::msgs::tf2_msgs::TFMessage;
use crate::ros::msgs::tql_planner::PlannerStatus;
use crate::ros::names::Resolver;
use crate::ros::params::declared;
use futures::StreamExt;
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue,
    Publisher, QosProfile,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::mpsc;

mod action;
mod action_server;
mod bond;
mod cache;
mod fleet;
mod get_plan;
mod goal_pose;
mod inputs;
mod lifecycle;
mod live;
mod map_intake;
mod node_params;
mod plan_output;
mod publishers;
pub mod replay;
mod report;
mod servers;
mod state;
mod through_poses;
mod validity;

use inputs::{qos, subscribe, MapInputs};
use node_params::{from_ros, to_ros};
pub use node_params::{load_params, LoadedParams};
use servers::ServiceRequest;
use state::{DdsPublishers, Logger, NodeState, Publishers, RobotPublishers};
/// Why the node could not start.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// A parameter file or `-p` value was refused.
    #[error("parameters: {0}")]
    Parameters(String),
    /// A name or namespace is invalid.
    #[error("{0}")]
    Name(#[from] super::names::NameError),
    /// DDS or node creation failed.
    #[error("ROS 2 setup failed: {0}")]
    Setup(String),
    /// `map_yaml` could not be loaded.
    #[error("map_yaml: {0}")]
    MapYaml(String),
    /// The live view (`foxglove_port`) could not start.
    #[error("foxglove_port: {0}")]
    Live(#[from] crate::live::LiveError),
}

fn setup<E: std::fmt::Debug>(e: E) -> NodeError {
    NodeError::Setup(format!("{e:?}"))
}

/// Runs the node until SIGINT or SIGTERM on a runtime of its own (two worker threads; learning
/// runs on the blocking pool).
///
/// The node's futures are polled here, in this crate, so that their code is generated with the
/// rest of it: polled from the binary, every async handler was compiled in the binary's crate,
/// alone at the end of a build.
pub fn run_blocking(args: RosArgs, domain_id: u16) -> Result<(), NodeError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| NodeError::Setup(format!("cannot start the runtime: {e}")))?;
    runtime.block_on(run(args, domain_id))
}

/// Runs the node until SIGINT or SIGTERM.
pub async fn run(args: RosArgs, domain_id: u16) -> Result<(), NodeError> {
    // Signal handlers first, so that a SIGINT or SIGTERM during start-up is not fatal, and made
    // once, so that a signal arriving while the loop body runs waits for the next poll.
    let mut sigint = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())
        .map_err(|e| NodeError::Setup(e.to_string()))?;
    let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .map_err(|e| NodeError::Setup(e.to_string()))?;
    let node_name = args
        .node_name
        .clone()
        .unwrap_or_else(|| "tql_planner".to_string());
    let namespace = args.namespace.clone().unwrap_or_else(|| "/".to_string());
    let resolver = Resolver::new(&namespace, &node_name, &args.remaps)?;
    let (params, ignored, notes) = load_params(&args, &node_name)?;
    let shared = Arc::new(Mutex::new(params.clone()));
    let (param_tx, mut param_rx) = mpsc::unbounded_channel::<String>();
    let mut options = NodeOptions::new().enable_rosout(true);
    for (name, _) in declared() {
        if let Some(v) = params.get(name) {
            options = options.declare_parameter(name, to_ros(&v));
        }
    }
    let validator_params = Arc::clone(&shared);
    let action_params = Arc::clone(&shared);
    let use_sim_time = Arc::new(AtomicBool::new(false));
    let sim_flag = Arc::clone(&use_sim_time);
    options = options
        .parameter_validator(Box::new(move |name, value| {
            let v = from_ros(value).ok_or_else(|| format!("unsupported type for '{name}'"))?;
            let mut trial = validator_params
                .lock()
                .map_err(|_| "internal lock error".to_string())?
                .clone();
            trial.set(name, &v).map_err(|e| e.to_string())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            if name == "use_sim_time" {
                sim_flag.store(
                    matches!(value, ParameterValue::Boolean(true)),
                    Ordering::Relaxed,
                );
                return Ok(());
            }
            let v = from_ros(value).ok_or_else(|| format!("unsupported type for '{name}'"))?;
            action_params
                .lock()
                .map_err(|_| "internal lock error".to_string())?
                .set(name, &v)
                .map_err(|e| e.to_string())?;
            let _ = param_tx.send(name.to_string());
            Ok(())
        }));
    let context =
        Context::with_options(ContextOptions::new().domain_id(domain_id)).map_err(setup)?;
    let mut node = context
        .new_node(
            NodeName::new(resolver.namespace(), &node_name).map_err(setup)?,
            options,
        )
        .map_err(setup)?;
    if params.use_sim_time {
        node.set_parameter("use_sim_time", ParameterValue::Boolean(true))
            .map_err(NodeError::Parameters)?;
        use_sim_time.store(true, Ordering::Relaxed);
    }
    let log = Logger {
        handle: Some(Arc::new(node.logging_handle())),
        level: args.log_level.unwrap_or(LogLevel::Info),
        name: node.fully_qualified_name(),
    };
    for note in notes {
        log.info(&note);
    }
    for name in ignored {
        log.warn(&format!(
            "parameter '{name}' in a parameters file is not declared by this node; ignored"
        ));
    }
    let name = |n: &str| -> Result<Name, NodeError> {
        let abs = resolver.resolve(n)?;
        Name::parse(&abs).map_err(setup)
    };
    let topic = |node: &Node, (n, pkg, ty): (&str, &str, &str), q: &QosProfile| {
        node.create_topic(&name(n)?, MessageTypeName::new(pkg, ty), q)
            .map_err(setup)
    };
    let latched = qos(true, true, 1);
    let reliable = qos(true, false, 10);
    // `map_topic` names an OccupancyGrid, or Nav2's raw costmap (`costmap_raw`), read as the
    // grid the same costmap publishes (`crate::ros::costmap_raw`).
    let raw = costmap_raw::is_raw_topic(&params.map_topic);
    if raw && !params.map_yaml.is_empty() {
        return Err(NodeError::Parameters(format!(
            "map_yaml publishes an OccupancyGrid on map_topic, and map_topic '{}' is a raw costmap (nav2_msgs/Costmap)",
            params.map_topic
        )));
    }
    let map_topic = if raw {
        ("nav2_msgs", "Costmap")
    } else {
        ("nav_msgs", "OccupancyGrid")
    };
    let map_topic = topic(
        &node,
        (params.map_topic.as_str(), map_topic.0, map_topic.1),
        &latched,
    )?;
    let update_type = if raw {
        ("nav2_msgs", "CostmapUpdate")
    } else {
        ("map_msgs", "OccupancyGridUpdate")
    };
    // nav2_costmap_2d publishes its patches reliable (volatile or transient local; a volatile
    // reader matches both).
    let update_topic = topic(
        &node,
        (
            &format!("{}_updates", params.map_topic),
            update_type.0,
            update_type.1,
        ),
        &reliable,
    )?;
    let map_inputs = if raw {
        MapInputs::Raw(
            subscribe::<Costmap>(&mut node, &map_topic)?,
            subscribe::<CostmapUpdate>(&mut node, &update_topic)?,
        )
    } else {
        MapInputs::Grid(
            subscribe::<OccupancyGrid>(&mut node, &map_topic)?,
            subscribe::<OccupancyGridUpdate>(&mut node, &update_topic)?,
        )
    };
    let t = topic(
        &node,
        ("goal_pose", "geometry_msgs", "PoseStamped"),
        &reliable,
    )?;
    let goal_sub = subscribe::<PoseStamped>(&mut node, &t)?;
    let robots = fleet::Robot::all(&params);
    // A fleet robot's `goal_pose` under its namespace (`fleet.rs`).
    let mut robot_goal_subs = Vec::new();
    for r in robots.iter().filter(|r| r.index.is_some()) {
        let t = topic(
            &node,
            (&r.relative("goal_pose"), "geometry_msgs", "PoseStamped"),
            &reliable,
        )?;
        robot_goal_subs.push(subscribe::<PoseStamped>(&mut node, &t)?);
    }
    let t = topic(
        &node,
        ("initialpose", "geometry_msgs", "PoseWithCovarianceStamped"),
        &reliable,
    )?;
    let init_sub = subscribe::<PoseWithCovarianceStamped>(&mut node, &t)?;
    let t = topic(
        &node,
        ("/tf", "tf2_msgs", "TFMessage"),
        &qos(true, false, 100),
    )?;
    let tf_sub = subscribe::<TFMessage>(&mut node, &t)?;
    let t = topic(
        &node,
        ("/tf_static", "tf2_msgs", "TFMessage"),
        &qos(true, true, 100),
    )?;
    let tf_static_sub = subscribe::<TFMessage>(&mut node, &t)?;
    let t = topic(
        &node,
        ("/clock", "rosgraph_msgs", "Clock"),
        &qos(false, false, 1),
    )?;
    let clock_sub = subscribe::<Clock>(&mut node, &t)?;
    let plan_topic = topic(&node, ("plan", "nav_msgs", "Path"), &latched)?;
    let markers_topic = topic(
        &node,
        ("q_value_markers", "visualization_msgs", "MarkerArray"),
        &latched,
    )?;
    let status_topic = topic(
        &node,
        ("planner_status", "tql_planner", "PlannerStatus"),
        &qos(true, false, 20),
    )?;
    let live = live::NodeLive::start(&params, &node_name).await?;
    // A fleet robot's plans and statuses go under its namespace too (`robot1/plan`).
    let mut robot_pubs = Vec::new();
    for r in robots.iter().filter(|r| r.index.is_some()) {
        let plan = topic(&node, (&r.relative("plan"), "nav_msgs", "Path"), &latched)?;
        let status = topic(
            &node,
            (
                &r.relative("planner_status"),
                "tql_planner",
                "PlannerStatus",
            ),
            &qos(true, false, 20),
        )?;
        robot_pubs.push(RobotPublishers {
            plan: node.create_publisher(&plan, None).map_err(setup)?,
            status: node.create_publisher(&status, None).map_err(setup)?,
        });
    }
    let pubs = Publishers::Dds(Box::new(DdsPublishers {
        plan: node.create_publisher(&plan_topic, None).map_err(setup)?,
        markers: node.create_publisher(&markers_topic, None).map_err(setup)?,
        status: node.create_publisher(&status_topic, None).map_err(setup)?,
        live: live.clone(),
        robots: robot_pubs,
    }));
    let map_pub: Option<Publisher<OccupancyGrid>> = if params.map_yaml.is_empty() {
        None
    } else {
        Some(node.create_publisher(&map_topic, None).map_err(setup)?)
    };
    let (action_tx, mut action_rx) = mpsc::unbounded_channel();
    let (through_tx, mut through_rx) = mpsc::unbounded_channel();
    let (request_tx, mut request_rx) = mpsc::unbounded_channel();
    let mut server_names = Vec::with_capacity(robots.len());
    for r in &robots {
        let names = [
            name(&r.relative("get_plan"))?,
            name(&r.relative("is_path_valid"))?,
            name(&r.relative("compute_path_to_pose"))?,
            name(&r.relative("compute_path_through_poses"))?,
        ];
        server_names.push((r.clone(), names));
    }
    let factory = servers::ServerFactory {
        robots: server_names,
        service_qos: qos(true, false, 10),
        // Action status: reliable, transient local, depth 1, as rclpy's action servers publish it.
        status_qos: qos(true, true, 1),
        to_pose: action_tx,
        through_poses: through_tx,
        requests: request_tx,
    };
    let (lifecycle_tx, mut lifecycle_rx) = mpsc::unbounded_channel();
    let t = topic(
        &node,
        ("~/transition_event", "lifecycle_msgs", "TransitionEvent"),
        &reliable,
    )?;
    let lifecycle_services = lifecycle::LifecycleServices::create(
        &mut node,
        &name,
        qos(true, false, 10),
        &t,
        lifecycle_tx,
    )?;
    // bondcpp: publisher depth 5, subscription depth 100, reliable and volatile.
    let bond_topic = topic(&node, ("bond", "bond", "Status"), &qos(true, false, 5))?;
    let bond_sub = node
        .create_subscription::<BondStatus>(&bond_topic, Some(qos(true, false, 100)))
        .map_err(setup)?;
    let spinner = node.spinner().map_err(setup)?;
    let spinner_task = tokio::spawn(spinner.spin());

    let (events_tx, mut events_rx) = mpsc::unbounded_channel();
    let mut bond = bond::Bond::new(
        node.create_publisher(&bond_topic, None).map_err(setup)?,
        &node_name,
        params.bond_heartbeat_period,
        log.clone(),
    );
    let mut state = NodeState::new(Arc::clone(&shared), log, use_sim_time, events_tx);
    if let Some(l) = &live {
        state.log.info(&format!(
            "live view: ws://{}:{} (Foxglove WebSocket)",
            params.foxglove_host,
            l.port()
        ));
    }
    state.live = live;
    // Managed, the servers come with configure; unmanaged, the node starts ACTIVE with them.
    let mut planner_servers = if state.lifecycle.current() == crate::ros::lifecycle::Primary::Active
    {
        Some(factory.create(&mut node)?)
    } else {
        None
    };
    if let Some(publisher) = &map_pub {
        let map = crate::io::load_map(std::path::Path::new(&params.map_yaml))
            .map_err(|e| NodeError::MapYaml(e.to_string()))?;
        let msg = convert::msg_from_occupancy(&map, &params.global_frame, state.now());
        let frame = MapFrame::from_info(&msg.info);
        let _ = publisher.async_publish(msg).await;
        state.take_map(&pubs, frame, map).await;
    }
    state.log.info(&format!(
        "ready: map {}, goals {}, plan {} (method {}, domain {domain_id}, lifecycle state {})",
        resolver.resolve(&params.map_topic)?,
        resolver.resolve("goal_pose")?,
        resolver.resolve("plan")?,
        params.settings.learning.method.name(),
        state.lifecycle.current().state().label
    ));
    if robots.iter().any(|r| r.index.is_some()) {
        let served: Vec<String> = robots
            .iter()
            .map(|r| resolver.resolve(&r.relative("compute_path_to_pose")))
            .collect::<Result<_, _>>()?;
        state.log.info(&format!(
            "fleet of {}: {} (starts from {}), up to {} plans at once",
            robots.len(),
            served.join(", "),
            robots
                .iter()
                .map(|r| r.base_frame(&params))
                .collect::<Vec<_>>()
                .join(", "),
            params.parallel_plans()
        ));
    }
    pubs.status(state.status(PlannerStatus::IDLE, "ready"))
        .await;

    let mut service_cancels: Vec<Arc<AtomicBool>> = Vec::new();
    {
        let (mut maps, mut map_updates) = map_inputs.streams();
        let mut goals = std::pin::pin!(goal_sub.async_stream());
        let mut robot_goals = futures::stream::select_all(
            robot_goal_subs
                .iter()
                .enumerate()
                .map(|(i, s)| Box::pin(s.async_stream().map(move |g| (i, g)))),
        );
        let mut inits = std::pin::pin!(init_sub.async_stream());
        let mut tfs = std::pin::pin!(tf_sub.async_stream());
        let mut tf_statics = std::pin::pin!(tf_static_sub.async_stream());
        let mut clocks = std::pin::pin!(clock_sub.async_stream());
        let mut bond_statuses = std::pin::pin!(bond_sub.async_stream());
        loop {
            tokio::select! {
                _ = sigint.recv() => break,
                _ = sigterm.recv() => break,
                Some(m) = maps.next() => match m {
                    Ok(msg) => state.on_map_message(&pubs, msg).await,
                    Err(e) => state.reject(&pubs, &format!("map message could not be read: {e}")).await,
                },
                Some(u) = map_updates.next() => match u {
                    Ok(msg) => state.on_map_update(&pubs, msg).await,
                    Err(e) => state.reject(&pubs, &format!("map update could not be read: {e}")).await,
                },
                Some(g) = goals.next() => match g {
                    Ok((msg, _)) => state.on_goal(&pubs, msg).await,
                    Err(e) => state.reject(&pubs, &format!("goal message could not be read: {e:?}")).await,
                },
                Some((i, g)) = robot_goals.next() => match (g, robots.get(i)) {
                    (Ok((msg, _)), Some(robot)) => state.on_robot_goal(robot, msg, &mut service_cancels),
                    (Err(e), _) => state.reject(&pubs, &format!("goal message could not be read: {e:?}")).await,
                    (Ok(_), None) => {}
                },
                Some(Ok((msg, _))) = inits.next() => state.on_initial_pose(&pubs, msg).await,
                Some(Ok((msg, _))) = tfs.next() => state.on_tf(&msg.transforms, false),
                Some(Ok((msg, _))) = tf_statics.next() => state.on_tf(&msg.transforms, true),
                Some(Ok((msg, _))) = clocks.next() => state.sim_time = Some(msg.clock),
                Some((robot, request)) = request_rx.recv() => {
                    let Some(servers) = planner_servers.as_ref().and_then(|s| s.robots.get(robot)) else { continue };
                    match request {
                        ServiceRequest::GetPlan { id, req, waited } => {
                            state.on_get_plan(&pubs, servers, (id, req, waited), &mut service_cancels).await;
                        }
                        ServiceRequest::IsPathValid(id, req) => {
                            let answer = state.is_path_valid(&req, &servers.robot);
                            if let Err(e) = servers.is_path_valid.async_send_response(id, answer).await {
                                state.log.warn(&format!("is_path_valid response not sent: {e:?}"));
                            }
                        }
                        ServiceRequest::Unreadable(what, e) => {
                            state.reject(&pubs, &format!("{what} request could not be read: {e}")).await;
                        }
                    }
                }
                Some(event) = events_rx.recv() => state.on_event(&pubs, event).await,
                Some((robot, event)) = action_rx.recv() => {
                    let action = planner_servers.as_mut().and_then(|s| s.robots.get_mut(robot)).map(|s| &mut s.to_pose);
                    match (event, action) {
                        (action::ActionEvent::Goal(h), Some(a)) => state.on_action_goal(a, h).await,
                        (action::ActionEvent::Cancel(h), Some(a)) => state.on_action_cancel(a, h).await,
                        (action::ActionEvent::Done(id, learned), a) => {
                            if let Some(a) = a {
                                a.finished(id);
                            }
                            state.keep_learned(learned.map(|l| vec![*l]).unwrap_or_default());
                        }
                        (action::ActionEvent::Waited(w), Some(a)) => state.on_action_waited(a, *w),
                        // From servers removed since (cleanup): nobody to answer.
                        (_, None) => {}
                    }
                },
                Some(name) = param_rx.recv() => state.on_parameter(&name),
                Some((robot, event)) = through_rx.recv() => {
                    let action = planner_servers.as_mut().and_then(|s| s.robots.get_mut(robot)).map(|s| &mut s.through_poses);
                    match (event, action) {
                        (through_poses::ThroughEvent::Goal(h), Some(a)) => state.on_through_goal(a, h).await,
                        (through_poses::ThroughEvent::Cancel(h), Some(a)) => state.on_through_cancel(a, h).await,
                        (through_poses::ThroughEvent::Done(id, learned), a) => {
                            if let Some(a) = a {
                                a.finished(id);
                            }
                            state.keep_learned(learned);
                        }
                        (through_poses::ThroughEvent::Waited(w), Some(a)) => state.on_through_waited(a, *w),
                        (_, None) => {}
                    }
                },
                Some(req) = lifecycle_rx.recv() => {
                    let servers = lifecycle::Servers { servers: &mut planner_servers, factory: &factory, node: &mut node };
                    lifecycle_services.handle(req, &mut state, &pubs, servers, &mut bond).await;
                }
                Some(Ok((msg, _))) = bond_statuses.next() => bond.on_status(&msg).await,
            }
        }
    }
    state.log.info("shutting down");
    if let Some(taken) = state.lifecycle.shut_down() {
        let servers = lifecycle::Servers {
            servers: &mut planner_servers,
            factory: &factory,
            node: &mut node,
        };
        lifecycle_services
            .carry_out(&taken, &mut state, &pubs, servers, &mut bond)
            .await;
    }
    if let Some(a) = &state.active {
        a.cancel.store(true, Ordering::Relaxed);
    }
    for c in &service_cancels {
        c.store(true, Ordering::Relaxed);
    }
    if let Some(s) = &planner_servers {
        s.stop_goals();
    }
    // Remove every endpoint and the participant explicitly, then give the DDS threads a moment
    // to tell the peers, so that they see the node leave instead of waiting for a lease timeout.
    drop((
        map_inputs,
        goal_sub,
        robot_goal_subs,
        init_sub,
        tf_sub,
        tf_static_sub,
        clock_sub,
        bond_sub,
        bond,
        pubs,
        map_pub,
        state,
    ));
    drop(planner_servers);
    drop(factory);
    drop(lifecycle_services);
    // RustDDS sends an endpoint's dispose from its event loop; let it run before the participant
    // goes (its own shutdown stops the loop right after queueing the disposes).
    tokio::time::sleep(std::time::Duration::from_millis(400)).await;
    node.stop_spinner();
    let _ = tokio::time::timeout(std::time::Duration::from_secs(2), spinner_task).await;
    drop(node);
    drop(context);
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    Ok(())
}
