# The paper's settings (section 5 of the TQL-RWKT-RRL paper), with every extension off.
# `tql_planner plan|bench|experiment --config config/paper.yaml` reproduces the paper profile
# exactly (a test checks the reference curves in config/reference/ against it); the node takes it
# as `--ros-args --params-file config/paper.yaml`.
tql_planner:
  ros__parameters:
    method: tql_rwkt
    alpha: 0.5
    gamma: 0.8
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
    boltzmann_temperature: 10.0
    boltzmann_decay: 0.98
    boltzmann_min_temperature: 0.1
    egreedy_stages: "1:0.6,100:0.8,200:0.95"
    # Extensions, all off: a zero table, one-step tentative tests, the stable-path criterion,
    # random tie-breaking.
    value_prior: zero
    lookahead: 0
    window_update: dijkstra
    reverse_backups: false
    convergence: stable_path
    random_ties: true
    bootstrap_state_values: false
    # The paper's agent starts on free cells only.
    escape_inscribed: false
    replan_repair: false
    # The paper's replan: the kept table with formula 5, no repair, no work bound, the path
    # as learned.
    replan_repair_lowered: false
    replan_propagate_lowered: false
    replan_work_bound: 0.0
    replan_keep_path: false
    replan_predict_fallback: false
    replan_backoff: false
    replan_goal_values: false
    replan_deepest_ties: false
    replan_floor_values: false
    # The current task's table only: no cache of other goals.
    value_cache_bytes: 0
    value_cache_complete: false
    # The paper's grid: 4-connected unit moves, every free cell costs the same.
    connectivity: 4
    cost_travel_multiplier: 0.0
    # The path as learned, one pose per cell centre.
    smoother: none
