tql_planner:
  ros__parameters:
    method: tql_rwkt
    gamma: 1.0
    lookahead: 64
    goal_tolerance: 0.1
    global_frame: map
