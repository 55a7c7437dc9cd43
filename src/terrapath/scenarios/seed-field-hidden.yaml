# seed-field-hidden: the report's reference field (seed-field) with obstacles the map does not
# show. The hidden ones lie on or near the initial A* path and are discovered by the sensor while
# driving (the report's on-line planner, its Figures 14 and 27): a circle across the path, a
# wide rectangle (the report's 8.1 "large obstacle" that only comes into view piece by piece), a
# line across the route, and a point beside it. One moving obstacle (an animal, the report's 8.4)
# walks back and forth across the route.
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
  - {shape: circle, center: [30, 27], radius: 2.5}
  - {shape: rectangle, center: [58, 43], size: 2, ratio: 2.0}
  - {shape: line, center: [76, 66], half_length: 5, orientation: horizontal}
  - {shape: point, center: [84, 80]}
moving_obstacles:
  - {shape: circle, center: [40, 42], radius: 1.0, waypoints: [[50, 28]], speed_mps: 0.6, loop: true}
start: {x: 10, y: 10, heading_deg: 0}
goal: {x: 90, y: 90}
vehicle: {length_m: 1.24, width_m: 0.74, wheelbase_m: 0.87, max_steer_deg: 22.5, speed_mps: 2.235}
planner: {method: astar}
drive: {replanner: incremental, sensor: {range_m: 10, fov_deg: 120}}
