# seed-field-dense: the report's reference field (seed-field) with many obstacles the map does not
# show, packed close to the route: eighteen hidden obstacles of the report's four shapes (points,
# rectangles, circles and ellipses, lines) on and beside the A* path and beside the paths that go
# round them (seed-field-hidden's four among them). Most keep 3 m or more from their neighbours;
# a few leave gaps of 1-2 m that the planning map's inflation closes, so the way round is longer
# than it looks. The true map stays solvable for every method, the car-like ones included. It
# tests re-planning again and again within a few metres, and splices that must not loop. The
# animal of seed-field-hidden walks back and forth across the route.
map:
  size_m: [100, 100]
  resolution_m: 1.0
  terrain: {random: {low: 1.0, high: 3.0, seed: 2012}}
obstacles:
  - {shape: circle, center: [50, 50], radius: 6}
  - {shape: circle, center: [25, 35], radius: 4}
  - {shape: ellipse, center: [70, 76], radius: 4, ratio: 2.0}
  - {shape: ellipse, center: [36, 82], radius: 3, ratio: 1.5}
  - {shape: rectangle, center: [30, 60], size: 4, ratio: 2.0}
  - {shape: rectangle, center: [76, 40], size: 6, ratio: 0.5}
  - {shape: rectangle, center: [55, 20], size: 3}
  - {shape: line, center: [62, 60], half_length: 10, orientation: vertical}
  - {shape: line, center: [40, 92], half_length: 12, orientation: horizontal}
  - {shape: line, center: [86, 62], half_length: 8, orientation: horizontal}
  - {shape: point, center: [20, 78]}
  - {shape: point, center: [64, 33]}
  - {shape: point, center: [86, 22]}
field: {max_cost: 25.0}
hidden_obstacles:
  - {shape: point, center: [16, 15]}
  - {shape: ellipse, center: [21, 22], radius: 1.5, ratio: 2.0}
  - {shape: circle, center: [30, 27], radius: 2.5}
  - {shape: line, center: [38, 31], half_length: 4, orientation: vertical}
  - {shape: rectangle, center: [45, 37], size: 1.5}
  - {shape: point, center: [50, 38]}
  - {shape: rectangle, center: [58, 43], size: 2, ratio: 2.0}
  - {shape: circle, center: [67, 55], radius: 2}
  - {shape: point, center: [64, 48]}
  - {shape: line, center: [76, 66], half_length: 5, orientation: horizontal}
  - {shape: ellipse, center: [80, 72], radius: 1.5, ratio: 0.5}
  - {shape: point, center: [84, 80]}
  - {shape: rectangle, center: [86, 84], size: 1}
  - {shape: line, center: [70, 62], half_length: 2, orientation: vertical}
  - {shape: point, center: [26, 12]}
  - {shape: circle, center: [40, 20], radius: 1.5}
  - {shape: line, center: [47, 28], half_length: 3, orientation: horizontal}
  - {shape: rectangle, center: [66, 40], size: 1}
moving_obstacles:
  - {shape: circle, center: [40, 42], radius: 1.0, waypoints: [[50, 28]], speed_mps: 0.6, loop: true}
start: {x: 10, y: 10, heading_deg: 0}
goal: {x: 90, y: 90}
vehicle: {length_m: 1.24, width_m: 0.74, wheelbase_m: 0.87, max_steer_deg: 22.5, speed_mps: 2.235}
planner: {method: astar}
drive: {replanner: incremental, sensor: {range_m: 10, fov_deg: 120}}
