# fpro's built-in aeroengine: a two-spool turbofan core with its external accessories.
# Engine axis = +x (front at x = 0, exhaust at x = 1400 mm), z up, y to the side.
# Angles in comments are positions around the axis, measured in the y-z plane from +y.
name: aeroengine
description: >
  Turbofan core (fan case, intermediate case, compressor, combustor, turbine, exhaust) as a
  body of revolution with flanges, an accessory gearbox with fuel pump, starter and
  generator underneath, oil tank, engine control unit, fuel-oil heat exchanger, fuel
  shut-off valve, bleed valve, igniter exciters, a harness ring with clamps and brackets;
  eight pipe tasks Pipe-1 ... Pipe-8 between accessory ports and casing bosses.
bounds: {min: [-100, -600, -600], max: [1500, 600, 600]}
resolution: 5
max_memory_mb: 256

obstacles:
  # --- core casing: stations [x, r] along the axis ----------------------------------------
  - type: revolve
    name: casing
    position: [0, 0, 0]
    axis: [1, 0, 0]
    profile:
      - [0, 440]      # fan case
      - [60, 455]
      - [340, 455]
      - [380, 430]    # intermediate case (conical)
      - [520, 320]
      - [560, 300]    # high-pressure compressor (conical)
      - [880, 270]
      - [920, 290]    # combustor
      - [1080, 300]
      - [1120, 290]   # turbine (conical)
      - [1260, 320]
      - [1300, 315]   # exhaust cone
      - [1400, 240]

  # --- flanges at the casing joints -----------------------------------------------------
  - {type: torus, name: flange-fan-rear, position: [340, 0, 0], axis: [1, 0, 0], major_radius: 455, minor_radius: 14}
  - {type: torus, name: flange-hpc-front, position: [560, 0, 0], axis: [1, 0, 0], major_radius: 300, minor_radius: 12}
  - {type: torus, name: flange-combustor-front, position: [900, 0, 0], axis: [1, 0, 0], major_radius: 280, minor_radius: 12}
  - {type: torus, name: flange-turbine-front, position: [1100, 0, 0], axis: [1, 0, 0], major_radius: 295, minor_radius: 12}
  - {type: torus, name: flange-turbine-rear, position: [1280, 0, 0], axis: [1, 0, 0], major_radius: 318, minor_radius: 12}

  # --- accessory gearbox (under the core) and the units it drives ------------------------
  - {type: box, name: gearbox, position: [760, 0, -430], size: [360, 240, 110]}
  - {type: box, name: gearbox-strut-front, position: [650, 0, -330], size: [30, 80, 100]}
  - {type: box, name: gearbox-strut-rear, position: [870, 0, -330], size: [30, 80, 100]}
  - {type: cylinder, name: fuel-pump, position: [520, -60, -430], axis: [1, 0, 0], radius: 55, length: 120}
  - {type: cylinder, name: starter, position: [1000, 50, -430], axis: [1, 0, 0], radius: 60, length: 120}
  - {type: cylinder, name: generator, position: [760, -185, -440], axis: [0, 1, 0], radius: 75, length: 130}

  # --- oil tank (right side, low) --------------------------------------------------------
  - {type: capsule, name: oil-tank, position: [740, 400, -200], axis: [1, 0, 0], radius: 75, length: 240}
  - {type: capsule, name: oil-tank-bracket-front, position: [660, 330, -165], axis: [0, 0.894, -0.447], radius: 12, length: 110}
  - {type: capsule, name: oil-tank-bracket-rear, position: [820, 330, -165], axis: [0, 0.894, -0.447], radius: 12, length: 110}

  # --- engine control unit (left side) ---------------------------------------------------
  - {type: box, name: engine-control-unit, position: [650, -420, 160], size: [240, 90, 200]}
  - {type: capsule, name: ecu-bracket-front, position: [580, -320, 122], axis: [0, -0.934, 0.356], radius: 12, length: 120}
  - {type: capsule, name: ecu-bracket-rear, position: [720, -315, 120], axis: [0, -0.934, 0.356], radius: 12, length: 120}

  # --- fuel system -----------------------------------------------------------------------
  - {type: box, name: fuel-oil-heat-exchanger, position: [1020, -330, -260], size: [200, 110, 110]}
  - {type: capsule, name: heat-exchanger-bracket, position: [1020, -260, -200], axis: [0, -0.78, -0.625], radius: 12, length: 80}
  - {type: cylinder, name: fuel-shutoff-valve, position: [790, -270, -330], axis: [0, 0, 1], radius: 30, length: 60}

  # --- air system and ignition -----------------------------------------------------------
  - {type: sphere, name: bleed-valve, position: [1000, 300, 270], radius: 45}
  - {type: cylinder, name: bleed-duct, position: [1000, 245, 221], axis: [0, 0.743, 0.669], radius: 25, length: 90}
  - {type: box, name: igniter-exciter-1, position: [1010, 150, 380], size: [110, 80, 60]}
  - {type: capsule, name: igniter-lead-1, position: [1010, 110, 315], axis: [0, -0.3, -0.954], radius: 8, length: 60}
  - {type: box, name: igniter-exciter-2, position: [1010, -380, 120], size: [110, 60, 90]}
  - {type: capsule, name: igniter-lead-2, position: [1010, -312, 95], axis: [0, 0.94, -0.34], radius: 8, length: 60}

  # --- electrical harness ring with clamps ----------------------------------------------
  - {type: torus, name: harness-ring, position: [800, 0, 0], axis: [1, 0, 0], major_radius: 335, minor_radius: 9}
  - {type: box, name: harness-clamp-1, position: [800, 237, 237], rotation_deg: [45, 0, 0], size: [30, 26, 26]}
  - {type: box, name: harness-clamp-2, position: [800, -237, 237], rotation_deg: [-45, 0, 0], size: [30, 26, 26]}
  - {type: box, name: harness-clamp-3, position: [800, 315, -115], rotation_deg: [-20, 0, 0], size: [30, 26, 26]}

  # --- casing bosses (pipe fittings on the casing) --------------------------------------
  - {type: cylinder, name: boss-fuel-manifold, position: [1000, -215.7, 215.7], axis: [0, -0.7071, 0.7071], radius: 18, length: 35}
  - {type: cylinder, name: boss-p3-tap, position: [1050, 53.5, 303.4], axis: [0, 0.1736, 0.9848], radius: 18, length: 35}
  - {type: cylinder, name: boss-rear-sump, position: [1240, -56.6, -320.8], axis: [0, -0.1736, -0.9848], radius: 18, length: 35}
  - {type: cylinder, name: boss-front-sump, position: [470, 184.6, 319.8], axis: [0, 0.5, 0.866], radius: 18, length: 35}

ports:
  - {name: pump-outlet, position: [520, -131, -430], direction: [0, -1, 0]}
  - {name: hx-fuel-in, position: [904, -330, -260], direction: [-1, 0, 0]}
  - {name: hx-fuel-out, position: [1136, -330, -260], direction: [1, 0, 0]}
  - {name: manifold-in, position: [1000, -237.6, 237.6], direction: [0, -0.7071, 0.7071]}
  - {name: ecu-p3-sense, position: [786, -420, 160], direction: [1, 0, 0]}
  - {name: p3-tap, position: [1050, 58.9, 334], direction: [0, 0.1736, 0.9848]}
  - {name: hx-oil-out, position: [1060, -330, -331], direction: [0, 0, -1]}
  - {name: gearbox-oil-in, position: [900, 136, -450], direction: [0, 1, 0]}
  - {name: tank-scavenge-in, position: [951, 400, -200], direction: [1, 0, 0]}
  - {name: rear-sump, position: [1240, -61.9, -351.3], direction: [0, -0.1736, -0.9848]}
  - {name: tank-vent, position: [700, 400, -109], direction: [0, 0, 1]}
  - {name: front-sump, position: [470, 200.1, 346.7], direction: [0, 0.5, 0.866]}
  - {name: bleed-sense, position: [1000, 300, 331], direction: [0, 0, 1]}
  - {name: ecu-bleed-sense, position: [700, -420, 276], direction: [0, 0, 1]}
  - {name: starter-air-in, position: [1076, 50, -430], direction: [1, 0, 0]}
  - {name: bleed-starter-out, position: [1000, 361, 270], direction: [0, 1, 0]}

pipes:
  - {name: Pipe-1, start: pump-outlet, target: hx-fuel-in}
  - {name: Pipe-2, start: hx-fuel-out, target: manifold-in}
  - {name: Pipe-3, start: ecu-p3-sense, target: p3-tap}
  - {name: Pipe-4, start: hx-oil-out, target: gearbox-oil-in}
  - {name: Pipe-5, start: tank-scavenge-in, target: rear-sump}
  - {name: Pipe-6, start: tank-vent, target: front-sump}
  - {name: Pipe-7, start: bleed-sense, target: ecu-bleed-sense}
  - {name: Pipe-8, start: bleed-starter-out, target: starter-air-in}

manufacturing: {R_min_mm: 100, kappa_range: [0, 0.01], tau_range: [-0.005, 0.005], k: 1.5, A0_mm: 40, v_z_mm_s: 1.5}
