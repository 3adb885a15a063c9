# The built-in engine with eight more pipes (Pipe-9 ... Pipe-16), sixteen in all, every port
# used once: a whole-engine layout that has to share space (docs/layout.md). The new
# pipes join casing bosses along the core (cooling air, drains, vents, oil feeds, pressure
# taps), over and around the harness ring, the bleed valve and the existing pipes' ports.
extends: aeroengine
name: aeroengine-dense
description: >
  The built-in turbofan (aeroengine) with sixteen pipe tasks: its eight, plus eight casing
  pipes Pipe-9 ... Pipe-16 between new bosses on the compressor, combustor and turbine
  cases.

obstacles:
  - {type: cylinder, name: boss-ipc-bleed-tap, position: [420, -204.3, 353.8], axis: [0, -0.5, 0.866], radius: 18, length: 35}
  - {type: cylinder, name: boss-hpt-cooling-in, position: [1180, -156.4, 270.9], axis: [0, -0.5, 0.866], radius: 18, length: 35}
  - {type: cylinder, name: boss-hpc-scavenge-out, position: [600, 175.7, 250.9], axis: [0, 0.5736, 0.8192], radius: 18, length: 35}
  - {type: cylinder, name: boss-lpt-scavenge-in, position: [1180, 308.1, 54.3], axis: [0, 0.9848, 0.1736], radius: 18, length: 35}
  - {type: cylinder, name: boss-ipc-drain-out, position: [470, 369.3, 0], axis: [0, 1, 0], radius: 18, length: 35}
  - {type: cylinder, name: boss-combustor-drain-in, position: [1060, 304.1, -53.6], axis: [0, 0.9848, -0.1736], radius: 18, length: 35}
  - {type: cylinder, name: boss-hpc-oil-supply, position: [600, -287.8, -104.7], axis: [0, -0.9397, -0.342], radius: 18, length: 35}
  - {type: cylinder, name: boss-tbh-oil-in, position: [1200, -274.7, -158.6], axis: [0, -0.866, -0.5], radius: 18, length: 35}
  - {type: cylinder, name: boss-front-vent-out, position: [450, -192.5, -333.4], axis: [0, -0.5, -0.866], radius: 18, length: 35}
  - {type: cylinder, name: boss-rear-vent-in, position: [1150, -129.5, -277.7], axis: [0, -0.4226, -0.9063], radius: 18, length: 35}
  - {type: cylinder, name: boss-ipc-air-out, position: [500, 244.5, -244.5], axis: [0, 0.7071, -0.7071], radius: 18, length: 35}
  - {type: cylinder, name: boss-tcc-air-in, position: [1140, 195.6, -233.1], axis: [0, 0.6428, -0.766], radius: 18, length: 35}
  - {type: cylinder, name: boss-fan-case-p2-tap, position: [400, 0, 424.3], axis: [0, 0, 1], radius: 18, length: 35}
  - {type: cylinder, name: boss-hpc-p2-sense, position: [850, -49.1, 278.5], axis: [0, -0.1736, 0.9848], radius: 18, length: 35}
  - {type: cylinder, name: boss-hpc-cooling-out, position: [700, -170.3, 243.2], axis: [0, -0.5736, 0.8192], radius: 18, length: 35}
  - {type: cylinder, name: boss-lpt-cooling-in, position: [1230, -318.7, 56.2], axis: [0, -0.9848, 0.1736], radius: 18, length: 35}

ports:
  - {name: ipc-bleed-tap, position: [420, -219.8, 380.7], direction: [0, -0.5, 0.866]}
  - {name: hpt-cooling-in, position: [1180, -171.9, 297.8], direction: [0, -0.5, 0.866]}
  - {name: hpc-scavenge-out, position: [600, 193.4, 276.3], direction: [0, 0.5736, 0.8192]}
  - {name: lpt-scavenge-in, position: [1180, 338.6, 59.7], direction: [0, 0.9848, 0.1736]}
  - {name: ipc-drain-out, position: [470, 400.3, 0], direction: [0, 1, 0]}
  - {name: combustor-drain-in, position: [1060, 334.6, -59], direction: [0, 0.9848, -0.1736]}
  - {name: hpc-oil-supply, position: [600, -316.9, -115.3], direction: [0, -0.9397, -0.342]}
  - {name: tbh-oil-in, position: [1200, -301.5, -174.1], direction: [0, -0.866, -0.5]}
  - {name: front-vent-out, position: [450, -208, -360.3], direction: [0, -0.5, -0.866]}
  - {name: rear-vent-in, position: [1150, -142.6, -305.8], direction: [0, -0.4226, -0.9063]}
  - {name: ipc-air-out, position: [500, 266.4, -266.4], direction: [0, 0.7071, -0.7071]}
  - {name: tcc-air-in, position: [1140, 215.5, -256.8], direction: [0, 0.6428, -0.766]}
  - {name: fan-case-p2-tap, position: [400, 0, 455.3], direction: [0, 0, 1]}
  - {name: hpc-p2-sense, position: [850, -54.5, 309], direction: [0, -0.1736, 0.9848]}
  - {name: hpc-cooling-out, position: [700, -188.1, 268.6], direction: [0, -0.5736, 0.8192]}
  - {name: lpt-cooling-in, position: [1230, -349.2, 61.6], direction: [0, -0.9848, 0.1736]}

pipes:
  - {name: Pipe-9, start: ipc-bleed-tap, target: hpt-cooling-in}
  - {name: Pipe-10, start: hpc-scavenge-out, target: lpt-scavenge-in}
  - {name: Pipe-11, start: ipc-drain-out, target: combustor-drain-in}
  - {name: Pipe-12, start: hpc-oil-supply, target: tbh-oil-in}
  - {name: Pipe-13, start: front-vent-out, target: rear-vent-in}
  - {name: Pipe-14, start: ipc-air-out, target: tcc-air-in}
  - {name: Pipe-15, start: fan-case-p2-tap, target: hpc-p2-sense}
  - {name: Pipe-16, start: hpc-cooling-out, target: lpt-cooling-in}
