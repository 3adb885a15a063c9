# A small scene for fast tests: two parts joined by two pipes around a block.
# S-1 passes the block in an S-bend, which needs bend reversal; S-2 arches over it, which
# rises R_min (100 mm) above its ports, so the bounds reach z = 400.
name: simple
description: Two parts, a block between them, a pillar and a ball; two pipe tasks.
bounds: {min: [0, 0, 0], max: [500, 300, 400]}
resolution: 10
obstacles:
  - {type: box, name: part-a, position: [25, 150, 150], size: [50, 80, 80]}
  - {type: box, name: part-b, position: [475, 150, 150], size: [50, 80, 80]}
  - {type: box, name: block, position: [250, 150, 150], size: [40, 120, 100]}
  - {type: cylinder, name: pillar, position: [150, 240, 150], axis: [0, 0, 1], radius: 20, length: 300}
  - {type: sphere, name: ball, position: [350, 70, 200], radius: 35}
ports:
  - {name: A, position: [65, 150, 150], direction: [1, 0, 0], diameter: 25}
  - {name: B, position: [435, 150, 150], direction: [-1, 0, 0], diameter: 25}
  - {name: C, position: [25, 150, 205], direction: [0, 0, 1], diameter: 25}
  - {name: D, position: [475, 150, 205], direction: [0, 0, 1], diameter: 25}
pipes:
  - {name: S-1, start: A, target: B, diameter: 25}
  - {name: S-2, start: C, target: D, diameter: 25}
manufacturing: {bend_reversal: true}
