"""The costmap server's obstacle and inflation layers on a laser (costmap_server.py), in numpy, as
nav2_costmap_2d's ObstacleLayer and InflationLayer make them in a global costmap.

- **Obstacle layer** (`ObstacleLayer::updateBounds`, defaults of nav2_bringup): each scan first
  clears, from the sensor's cell along each beam that returned (a range in [range_min,
  range_max): with `inf_is_valid` false a beam that saw nothing clears nothing), every cell
  `raytraceLine` visits (Bresenham, the end cell included) out to `raytrace_max_range` (3.0 m);
  then marks LETHAL the cell of each return nearer than `obstacle_max_range` (2.5 m); then
  clears the robot's footprint (`footprint_clearing_enabled`, a round footprint of the robot's
  radius). Cells no beam has crossed stay NO_INFORMATION, which the master grid's max ignores.
- **Inflation** (the same formula as `src/core/costmap.rs` and the static layer's CLI: 254 on the
  obstacle, 253 within the robot radius, `252 exp(-K (d - r))` out to the inflation radius, an
  unknown cell taking only costs >= 253), applied to the obstacle layer's marks that the static
  layer does not already hold (those are inflated there already: the max of the two inflations
  is the inflation of the union, as Nav2's layered costmap computes it). After a scan only the
  box of changed marks grown by the inflation radius is recomputed, from the marks within twice
  the radius, so an update costs the box, not the map.
- **Translation** to OccupancyGrid values by Nav2's table (0 -> 0, 1..252 -> 1 + 97 (c - 1) / 251,
  253 -> 99, 254 -> 100, 255 -> -1).
"""
import math

import numpy as np

LETHAL, INSCRIBED, NO_INFORMATION, FREE = 254, 253, 255, 0


def inflation_cost(d, resolution, robot_radius, scaling):
    """The cost of a cell `d` cells from the nearest lethal one (`computeCost`)."""
    if d == 0.0:
        return LETHAL
    if d * resolution <= robot_radius:
        return INSCRIBED
    return int((INSCRIBED - 1) * math.exp(-scaling * (d * resolution - robot_radius)))


def translation_table():
    """Nav2's cost -> OccupancyGrid value, as a 256-entry lookup."""
    t = np.array([1 + (97 * (c - 1)) // 251 for c in range(256)], dtype=np.int8)
    t[0], t[INSCRIBED], t[LETHAL], t[NO_INFORMATION] = 0, 99, 100, -1
    return t


TRANSLATE = translation_table()


def kernel(resolution, robot_radius, inflation_radius, scaling):
    """The inflation of one lethal cell, a (2R+1)^2 array of costs around it."""
    radius = math.ceil(inflation_radius / resolution)
    r = int(radius)
    k = np.zeros((2 * r + 1, 2 * r + 1), dtype=np.uint8)
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            d = math.hypot(dx, dy)
            if d <= radius:
                k[dy + r, dx + r] = inflation_cost(d, resolution, robot_radius, scaling)
    return k


def grow(box, by, w, h):
    """Box (x0, y0, x1, y1), end exclusive, grown by `by` cells on each side within w x h."""
    x0, y0, x1, y1 = box
    return max(0, x0 - by), max(0, y0 - by), min(w, x1 + by), min(h, y1 + by)


def union(a, b):
    if a is None or b is None:
        return a or b
    return min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3])


def box_of(mask, at=(0, 0)):
    """The box (x0, y0, x1, y1) of the true cells of `mask`, offset by `at`, or None."""
    ys, xs = np.nonzero(mask)
    if not len(xs):
        return None
    return at[0] + int(xs.min()), at[1] + int(ys.min()), at[0] + int(xs.max()) + 1, at[1] + int(ys.max()) + 1


def raytrace_cells(x0, y0, x1, y1, max_cells):
    """The cells `raytraceLine(x0, y0, x1, y1, max_cells)` visits for each line (arrays of end
    cells), flattened: Bresenham along the dominant axis from the start, error starting at half
    the dominant length, stopping after min(scale * length, length) steps, the last cell included."""
    dxf, dyf = x1 - x0, y1 - y0
    dist = np.hypot(dxf, dyf)
    scale = np.where(dist > 0, np.minimum(1.0, max_cells / np.where(dist > 0, dist, 1.0)), 1.0)
    ax, ay = np.abs(dxf), np.abs(dyf)
    x_major = ax >= ay
    da = np.where(x_major, ax, ay)  # dominant length
    db = np.where(x_major, ay, ax)
    end = np.minimum((scale * da).astype(np.int64), da)
    k = np.arange(int(end.max()) + 1 if len(end) else 1)[None, :]
    keep = k <= end[:, None]
    minor = (da[:, None] // 2 + k * db[:, None]) // np.maximum(da, 1)[:, None]
    sx, sy = np.sign(dxf)[:, None], np.sign(dyf)[:, None]
    xs = x0 + np.where(x_major[:, None], k * sx, minor * sx)
    ys = y0 + np.where(x_major[:, None], minor * sy, k * sy)
    return xs[keep], ys[keep]


class ObstacleLayer:
    """The obstacle layer's marks and their inflation, over a map of `width` x `height` cells."""

    def __init__(self, width, height, resolution, origin, robot_radius, inflation_radius, scaling,
                 obstacle_max_range=2.5, raytrace_max_range=3.0):
        self.w, self.h, self.res = width, height, resolution
        self.ox, self.oy = origin
        self.robot_radius = robot_radius
        self.obstacle_max_range, self.raytrace_max_range = obstacle_max_range, raytrace_max_range
        self.kernel = kernel(resolution, robot_radius, inflation_radius, scaling)
        self.r = self.kernel.shape[0] // 2
        self.marks = np.full((height, width), NO_INFORMATION, dtype=np.uint8)
        self.cost = np.zeros((height, width), dtype=np.uint8)  # the inflation of `sources`
        self.static_lethal = np.zeros((height, width), dtype=bool)

    def fits(self, width, height, resolution, origin):
        return (width, height, resolution, tuple(origin)) == (self.w, self.h, self.res, (self.ox, self.oy))

    def to_cells(self, x, y):
        return np.floor((x - self.ox) / self.res).astype(np.int64), np.floor((y - self.oy) / self.res).astype(np.int64)

    def update(self, sensor, robot, angles, ranges, range_min, range_max):
        """One scan from `sensor` (x, y in the map) with the robot's centre at `robot`: clear,
        mark, clear the footprint. Returns the box of cells whose inflated cost changed, or None."""
        before = self.marks == LETHAL
        cx, cy = self.to_cells(np.array([sensor[0]]), np.array([sensor[1]]))
        sx, sy = int(cx[0]), int(cy[0])
        if 0 <= sx < self.w and 0 <= sy < self.h:  # Nav2 cannot raytrace from off the map either
            ok = np.isfinite(ranges) & (ranges >= range_min) & (ranges < range_max)
            wx = sensor[0] + ranges[ok] * np.cos(angles[ok])
            wy = sensor[1] + ranges[ok] * np.sin(angles[ok])
            self.clear_rays(sensor, sx, sy, wx, wy)
            near = np.hypot(wx - sensor[0], wy - sensor[1]) < self.obstacle_max_range
            mx, my = self.to_cells(wx[near], wy[near])
            on = (mx >= 0) & (mx < self.w) & (my >= 0) & (my < self.h)
            self.marks[my[on], mx[on]] = LETHAL
        self.clear_footprint(robot)
        return self.reinflate(before ^ (self.marks == LETHAL))

    def clear_rays(self, sensor, sx, sy, wx, wy):
        """`raytraceFreespace`: each end clipped to the map as Nav2 clips it, then its line cleared."""
        ox, oy = sensor
        a, b = wx - ox, wy - oy
        x_end, y_end = self.ox + self.w * self.res, self.oy + self.h * self.res
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = wx < self.ox
            wy = np.where(lo, oy + b * (self.ox - ox) / a, wy)
            wx = np.where(lo, self.ox, wx)
            lo = wy < self.oy
            wx = np.where(lo, ox + a * (self.oy - oy) / b, wx)
            wy = np.where(lo, self.oy, wy)
            hi = wx > x_end
            wy = np.where(hi, oy + b * (x_end - ox) / a, wy)
            wx = np.where(hi, x_end - 0.001, wx)
            hi = wy > y_end
            wx = np.where(hi, ox + a * (y_end - oy) / b, wx)
            wy = np.where(hi, y_end - 0.001, wy)
        x1, y1 = self.to_cells(wx, wy)
        on = (x1 >= 0) & (x1 < self.w) & (y1 >= 0) & (y1 < self.h)
        max_cells = max(0.0, math.ceil(self.raytrace_max_range / self.res))  # cellDistance
        xs, ys = raytrace_cells(sx, sy, x1[on], y1[on], max_cells)
        self.marks[ys, xs] = FREE

    def clear_footprint(self, robot):
        if robot is None:
            return
        k = int(math.ceil(self.robot_radius / self.res)) + 1
        cx, cy = self.to_cells(np.array([robot[0]]), np.array([robot[1]]))
        x0, y0, x1, y1 = grow((int(cx[0]), int(cy[0]), int(cx[0]) + 1, int(cy[0]) + 1), k, self.w, self.h)
        if x0 >= x1 or y0 >= y1:
            return
        xs = self.ox + (np.arange(x0, x1) + 0.5) * self.res
        ys = self.oy + (np.arange(y0, y1) + 0.5) * self.res
        inside = np.hypot(xs[None, :] - robot[0], ys[:, None] - robot[1]) <= self.robot_radius
        region = self.marks[y0:y1, x0:x1]
        region[inside] = FREE

    def set_static(self, static_values):
        """Takes the static layer (OccupancyGrid values, rows from the map's bottom): its lethal
        cells need no inflation from this layer. Returns the box whose cost changed, or None."""
        lethal = static_values >= 100
        changed = lethal ^ self.static_lethal
        self.static_lethal = lethal
        return self.reinflate(changed & (self.marks == LETHAL))

    def clear(self):
        """ClearEntireCostmap: every mark forgotten. Returns the box whose cost changed, or None."""
        changed = self.marks == LETHAL
        self.marks[:] = NO_INFORMATION
        return self.reinflate(changed)

    def reinflate(self, changed):
        """Recomputes `cost` over the box of `changed` sources grown by the radius, from the
        sources within twice the radius. Returns the box whose cost changed, or None."""
        box = box_of(changed)
        if box is None:
            return None
        r = self.r
        tx0, ty0, tx1, ty1 = grow(box, r, self.w, self.h)
        sx0, sy0, sx1, sy1 = grow(box, 2 * r, self.w, self.h)
        sources = (self.marks[sy0:sy1, sx0:sx1] == LETHAL) & ~self.static_lethal[sy0:sy1, sx0:sx1]
        # Stamped into the source box padded by the radius, so that no stamp needs clipping.
        acc = np.zeros((sy1 - sy0 + 2 * r, sx1 - sx0 + 2 * r), dtype=np.uint8)
        for y, x in zip(*np.nonzero(sources)):
            window = acc[y:y + 2 * r + 1, x:x + 2 * r + 1]
            np.maximum(window, self.kernel, out=window)
        new = acc[ty0 - sy0 + r:ty1 - sy0 + r, tx0 - sx0 + r:tx1 - sx0 + r]
        old = self.cost[ty0:ty1, tx0:tx1]
        diff = box_of(new != old, (tx0, ty0))
        self.cost[ty0:ty1, tx0:tx1] = new
        return diff


def combine(static_values, cost):
    """The master grid's OccupancyGrid values: the static layer's (already inflated, translated)
    and this layer's inflated costs, the larger of the two; an unknown cell takes only >= 253."""
    mine = TRANSLATE[cost]
    return np.where(static_values < 0, np.where(cost >= INSCRIBED, mine, np.int8(-1)),
                    np.maximum(static_values, mine)).astype(np.int8)
