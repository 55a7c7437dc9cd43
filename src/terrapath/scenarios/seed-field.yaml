# seed-field: the report's reference field (docs/conventions.md, The reference vehicle and field).
# 100 x 100 m at 1 m cells, i.i.d. random terrain cost per cell in [1, 3] (the report's style),
# a dozen obstacles of the report's four shapes with their decaying cost fields (25 at the
# edge, reach per shape as in the report), start (10, 10) heading east, goal (90, 90).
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
start: {x: 10, y: 10, heading_deg: 0}
goal: {x: 90, y: 90}
vehicle: {length_m: 1.24, width_m: 0.74, wheelbase_m: 0.87, max_steer_deg: 22.5, speed_mps: 2.235}
planner: {method: astar}
