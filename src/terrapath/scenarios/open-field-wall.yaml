# open-field-wall: open-field's smooth terrain with hidden obstacles larger than the sensor's field
# of view (10 m range, 120 deg: at most about 17 m across). A 78 m wall across the route (x = 52,
# from y = 22 to the north edge) comes into view piece by piece, so each re-plan aims at the end
# of the part seen so far and the wall goes on; the only way round is south of it, a detour of
# about 30 m off the straight route. Behind it a 20 m x 20 m rectangle, also wider than the view,
# stands on the way from the wall's end to the goal. An animal walks back and forth through the
# gap south of the wall.
map:
  size_m: [100, 100]
  resolution_m: 1.0
  terrain: {random: {low: 1.0, high: 2.0, seed: 3, smooth_m: 6.0}}
obstacles:
  - {shape: circle, center: [40, 45], radius: 5}
  - {shape: rectangle, center: [65, 58], size: 3, ratio: 2.0}
  - {shape: point, center: [25, 60]}
field: {max_cost: 25.0}
hidden_obstacles:
  - {shape: line, center: [52, 61], half_length: 39, orientation: vertical}
  - {shape: rectangle, center: [74, 33], size: 10}
moving_obstacles:
  - {shape: circle, center: [44, 17], radius: 1.0, waypoints: [[62, 17]], speed_mps: 0.6, loop: true}
start: {x: 10, y: 50, heading_deg: 0}
goal: {x: 90, y: 50}
vehicle: {length_m: 1.24, width_m: 0.74, wheelbase_m: 0.87, max_steer_deg: 22.5, speed_mps: 2.235}
planner: {method: astar}
drive: {replanner: incremental, sensor: {range_m: 10, fov_deg: 120}}
