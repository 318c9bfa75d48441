std_msgs/Header header
float32 route_cost
RouteNode[] nodes # ordered set of nodes of the route
RouteEdge[] edges # ordered set of edges that connect nodes
