"""The world the simulated robot's laser sees (sim_robot.py): the static map's occupied cells and
N people, discs of 0.3 m radius walking about 1 m/s on seeded random walks over free space, and a
raycaster that gives a sensor_msgs/LaserScan's ranges from a pose (by default a TurtleBot3's
LDS-01: 360 beams, 0.12-3.5 m).

People never walk through a wall or unknown space (their whole disc stays on free cells), and
keep away from the robot and its goal, as the issue's people benchmark keeps them off the robot's
and the goal's cells: a person on the robot makes its start an obstacle (START_OCCUPIED) and one
standing on the goal makes every plan fail until it moves. Not a part of the stack itself: the
robot imports it."""
import math
from collections import deque

import numpy as np

OCCUPIED = 65  # as map_server's trinary values and the node's default threshold
RAY_STEP = 0.5  # of a cell: the walls' raycast samples each ray this finely
TURN_SIGMA = 1.5  # rad/sqrt(s): how fast a walker's heading wanders
TRIES = 12  # new headings a blocked walker tries before it waits a step


def disc_offsets(radius_cells):
    """(dx, dy) of the cells whose centres lie within `radius_cells` of a cell's centre."""
    r = int(math.ceil(radius_cells))
    return [(dx, dy) for dy in range(-r, r + 1) for dx in range(-r, r + 1)
            if dx * dx + dy * dy <= radius_cells * radius_cells]


class World:
    """The static map and the people walking on it; `step` moves them, `scan` raycasts."""

    def __init__(self, grid, people=3, seed=1, radius=0.3, speed=1.0, keep_away=0.6, avoid=()):
        self.rng = np.random.default_rng(seed)
        self.radius, self.speed, self.keep_away = radius, speed, keep_away
        self.people = []  # [x, y, heading] each
        self.set_map(grid)
        self.spawn(people, avoid)

    def set_map(self, grid):
        """Takes a new static map (the injector's wall is in the world too)."""
        self.w, self.h, self.res = grid["width"], grid["height"], grid["resolution"]
        self.ox, self.oy = grid["origin"][0], grid["origin"][1]
        data = np.asarray(grid["data"], dtype=np.int16).reshape(self.h, self.w)
        self.occupied = data >= OCCUPIED
        # Where a person's centre may be: every cell its disc covers is known and free.
        blocked = data != 0
        walkable = ~blocked
        pad = int(math.ceil(self.radius / self.res)) + 1
        padded = np.pad(blocked, pad, constant_values=True)
        for dx, dy in disc_offsets(self.radius / self.res + 0.5):
            walkable &= ~padded[pad + dy:pad + dy + self.h, pad + dx:pad + dx + self.w]
        self.walkable = walkable
        # A person the new map put in a wall steps out to the nearest place they can stand.
        rs, cs = np.nonzero(walkable)
        for person in self.people:
            if len(rs) and not self.can_stand(person[0], person[1]):
                c, r = self.cell(person[0], person[1])
                k = int(np.argmin((cs - c) ** 2 + (rs - r) ** 2))
                person[0], person[1] = self.centre(int(cs[k]), int(rs[k]))

    def cell(self, x, y):
        return int(math.floor((x - self.ox) / self.res)), int(math.floor((y - self.oy) / self.res))

    def can_stand(self, x, y):
        c, r = self.cell(x, y)
        return 0 <= c < self.w and 0 <= r < self.h and bool(self.walkable[r, c])

    def spawn(self, n, avoid):
        """`n` people on walkable cells connected to the first point of `avoid` (the robot), at
        least 1 m from it, or anywhere walkable when it has none."""
        cells = self.reachable_from(*avoid[0]) if avoid else None
        if not cells:
            rs, cs = np.nonzero(self.walkable)
            cells = list(zip(cs.tolist(), rs.tolist()))
        far = [c for c in cells if all(math.dist(self.centre(*c), p) >= 1.0 for p in avoid)] or cells
        for k in self.rng.choice(len(far), size=min(n, len(far)), replace=False) if far else []:
            x, y = self.centre(*far[int(k)])
            self.people.append([x, y, float(self.rng.uniform(-math.pi, math.pi))])

    def centre(self, c, r):
        return self.ox + (c + 0.5) * self.res, self.oy + (r + 0.5) * self.res

    def reachable_from(self, x, y):
        """Walkable cells 4-connected to the one nearest (x, y) (the robot stands there, and
        people spawned elsewhere, outside the arena's walls, would never be seen)."""
        rs, cs = np.nonzero(self.walkable)
        if not len(rs):
            return []
        c0, r0 = self.cell(x, y)
        k = int(np.argmin((cs - c0) ** 2 + (rs - r0) ** 2))
        start = (int(cs[k]), int(rs[k]))
        seen, todo = {start}, deque([start])
        while todo:
            c, r = todo.popleft()
            for n in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
                if n not in seen and 0 <= n[0] < self.w and 0 <= n[1] < self.h and self.walkable[n[1], n[0]]:
                    seen.add(n)
                    todo.append(n)
        return sorted(seen)

    def step(self, dt, robot, goal=None):
        """Walks every person for `dt` s. A move is taken when the disc stays on free space and
        does not come within `keep_away` of the robot or the goal (a move away from them is
        always allowed, so that a robot driving at a person does not pin it)."""
        keep = [p for p in (robot, goal) if p is not None]
        for person in self.people:
            x, y, th = person
            th += float(self.rng.normal(0.0, TURN_SIGMA * math.sqrt(dt)))
            for attempt in range(TRIES + 1):
                nx, ny = x + self.speed * dt * math.cos(th), y + self.speed * dt * math.sin(th)
                if self.can_stand(nx, ny) and all(
                        math.dist((nx, ny), p) >= self.keep_away or math.dist((nx, ny), p) > math.dist((x, y), p)
                        for p in keep):
                    x, y = nx, ny
                    break
                th = float(self.rng.uniform(-math.pi, math.pi))
            person[:] = [x, y, th]

    def scan(self, pose, beams=360, range_min=0.12, range_max=3.5):
        """Ranges (float, inf where nothing is hit within range_max) of `beams` rays from `pose`
        (x, y, yaw of the sensor) counter-clockwise from straight ahead, as an LDS-01 sweeps."""
        x0, y0, yaw = pose
        angles = yaw + np.arange(beams) * (2.0 * math.pi / beams)
        dx, dy = np.cos(angles), np.sin(angles)
        ranges = self.wall_ranges(x0, y0, dx, dy, range_max)
        for px, py, _ in self.people:
            ranges = np.minimum(ranges, disc_ranges(x0, y0, dx, dy, px, py, self.radius))
        ranges[(ranges < range_min) | (ranges >= range_max)] = np.inf
        return ranges

    def wall_ranges(self, x0, y0, dx, dy, range_max):
        """Per ray, the distance to the first sample inside an occupied cell (inf if none)."""
        step = RAY_STEP * self.res
        s = np.arange(1, int(range_max / step) + 2) * step
        xs = x0 + dx[:, None] * s[None, :]
        ys = y0 + dy[:, None] * s[None, :]
        cs = np.floor((xs - self.ox) / self.res).astype(np.int64)
        rs = np.floor((ys - self.oy) / self.res).astype(np.int64)
        inside = (cs >= 0) & (cs < self.w) & (rs >= 0) & (rs < self.h)
        hit = np.zeros(cs.shape, dtype=bool)
        hit[inside] = self.occupied[rs[inside], cs[inside]]
        # A ray that leaves the map sees nothing beyond it.
        hit &= np.cumsum(~inside, axis=1) == 0
        first = np.argmax(hit, axis=1)
        return np.where(hit[np.arange(len(dx)), first], s[first], np.inf)


def disc_ranges(x0, y0, dx, dy, px, py, radius):
    """Per ray, the distance to where it enters the disc at (px, py), inf if it misses (or the
    sensor is inside it)."""
    mx, my = px - x0, py - y0
    b = mx * dx + my * dy
    disc = b * b - (mx * mx + my * my - radius * radius)
    t = b - np.sqrt(np.maximum(disc, 0.0))
    return np.where((disc >= 0) & (t > 0), t, np.inf)
