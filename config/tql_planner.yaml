# Parameters of tql_planner_node (a standard ROS 2 parameters file):
#   tql_planner_node --ros-args --params-file config/tql_planner.yaml
# The same file works with `tql_planner plan --config` (node-only parameters are skipped there).
# These are the planner's defaults (the scaled profile, README "Scaling to robot maps");
# config/paper.yaml holds the paper's settings.
tql_planner:
  ros__parameters:
    # Learner: q_boltzmann, q_egreedy, tql or tql_rwkt (TQL-RWKT-RRL).
    method: tql_rwkt
    alpha: 0.5
    gamma: 1.0
    reward_obstacle: -300.0
    reward_edge: -300.0
    reward_goal: 100.0
    reward_step: -1.0
    r_b: -300.0
    window: 4
    source_episodes: 50
    tql_bootstrap: successor
    max_episodes: 400
    max_steps_per_episode: 0
    convergence_episodes: 3
    stop_on_convergence: true
    boltzmann_temperature: 10.0
    boltzmann_decay: 0.98
    boltzmann_min_temperature: 0.1
    egreedy_stages: "1:0.6,100:0.8,200:0.95"
    # Extensions (off in config/paper.yaml): the obstacle-free prior over the whole map with
    # formula 5, deep tentative tests whose windows may grow to the goal (25,000,000 cells, the
    # largest default map) with the adaptive (RTAA*) update, convergence on a zero Bellman
    # residual along the walked path (and gamma 1 above).
    value_prior: obstacle_free
    lookahead: 25000000
    window_update: adaptive
    reverse_backups: false
    convergence: bellman_residual
    random_ties: true
    bootstrap_state_values: true
    # A start or goal in the inscribed band (beside a wall) plans out of it the cheapest way.
    escape_inscribed: true
    # A replan after a map change repairs the kept table and reuses the kept path's unchanged
    # tail (README "Replanning"); a change of more than this share of the cells starts afresh.
    replan_repair: true
    replan_fallback_share: 0.05
    # After costs fell (obstacles removed, people walked on) the repair raises exactly the
    # kept values the change made too low (LPA*'s over-consistent states).
    replan_repair_lowered: true
    # Off: a chain of mixed updates found replans above the optimum with it (README).
    replan_propagate_lowered: false
    # A replan that would test more than this many times a fresh plan's estimated cells plans
    # afresh instead (planner_status.fell_back); 0 sets no bound.
    replan_work_bound: 1.0
    # The kept path comes back unchanged when it still costs what the replan found.
    replan_keep_path: true
    # On a costmap, a replan that would search most of the way before the kept path's tail
    # plans afresh at once; after a repair fell back, the next 1, 3, 7, 15 replans do too.
    replan_predict_fallback: true
    replan_backoff: true
    # A replan repairs a goal-rooted value layer (D* Lite) kept beside the Q-table: costs that
    # rose and fell in one update are repaired in one pass (README "Replanning").
    replan_goal_values: true
    # Its queue breaks ties toward the cell nearest the robot, as the tuned A* does, once the
    # values that must rise are out (README "Replanning"); off, D* Lite's order.
    replan_deepest_ties: true
    # A completed layer keeps floor values (each cell's lowest state since it was built): a
    # lower bound that rising costs leave as it is, guiding an A* from the robot that stops
    # where the floor is the truth (README "Replanning"); off, D* Lite's exact values.
    replan_floor_values: true
    time_budget_s: 10.0
    seed: 1
    # What each plan learned is kept by goal, up to this many bytes (least recently used goals
    # dropped first; the last goal planned is always kept): a request to a cached goal from any
    # start learns from its values (README "The goal-value cache").
    value_cache_bytes: 268435456
    # ... and at most this many goals: a robot's places are tens, and a goal asked once only costs
    # memory.
    value_cache_goals: 64
    # Between requests each cached goal's values are computed for the whole map (a search from
    # the goal, about one NavFn run), so that a later request from any start reads its path out.
    value_cache_complete: true
    # Goals' floor layers (replan_floor_values) are built on the lowest state each cell has had
    # since the map came, so people standing where a layer is built leave no floor to lower.
    value_cache_floor_map: true
    # Each map change is taken into the cached goals as it comes (formula 5, their floor layers'
    # intake) instead of at the next request to each: a request pays no change since.
    value_cache_take_in: true
    # Grid: 8-connected octile moves (diagonals sqrt(2), no corner cutting); a move into a free
    # cell of value v costs length * (1 + cost_travel_multiplier * v / 100), as Smac 2D.
    # occupied_threshold is left at its default, 65 (map_server's occupied_thresh 0.65), and not
    # set here: on a costmap input (map_topic global_costmap/costmap or costmap_raw) an unset
    # threshold becomes 99, so only inscribed (99) and lethal (100) cells block, as in Nav2.
    allow_unknown: false
    connectivity: 8
    cost_travel_multiplier: 2.0
    robot_radius: 0.0
    # The path handed on (plan, the actions' and get_plan's paths): smac (Nav2 Smac 2D's
    # smoother: gradient descent with w_smooth 0.3, w_data 0.2, two refinements, a sweep that puts
    # a pose on a blocked or inscribed cell reverted), any_angle (line-of-sight shortcuts that
    # never raise the cost) or none (cell centres). Costs and moves reported are the grid path's.
    smoother: smac
    # Frames and TF.
    global_frame: map
    robot_base_frame: base_link
    transform_tolerance: 0.5
    goal_tolerance: 0.0
    # Optional map_server YAML to load and publish on `map` at start.
    map_yaml: ""
    # Output.
    max_marker_cells: 1000
    max_marker_arrows: 300
    status_every_episodes: 10
    # Largest map (width x height) accepted; larger ones are refused before allocating.
    max_map_cells: 25000000
