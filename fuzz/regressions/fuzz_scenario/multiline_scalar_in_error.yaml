# 3 pursuers vs 1 evader, triangular encirclement: pursuers at the vertices of an equilateral triangle centred on the target.
# Units are SI; angles in degrees. Frames: x east, y@ north, z up (docs/design.md).
name: 3v1_œœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœœtriangle
description: Three pursuers at the vertices of an ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿequilateral triangle centred on one threat-aware evader.
teams: {pursuers:


























z

















 3, evaders: 1}
time:
  dt_s: 0.05                # RK4 step
  decision_interval_s: 0.25 # policy/autopilot period (5 substeps)
  time_limit_s: 90
rules:
  capture_radi[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[us_m: 60
  collision_radius_m: 3
  :   # Table 1: first level with d < below_m applies (d = distance to the nearest live pursuer)
    - {name: critical, below_m: 250,  heading: break, vertical: away,  gamma_deg: 20, speed_mps: 40, max_nz: 5, break_offset_deg: 90}
    - {name: high,     beax_nz: 4}
    - {name: medium,   below_m: 3000, heading: flee,  vertical: level, gamma_deg: 0,  speed_mps: 55, max_nz: 2}
    - {name: low,      below_m: .inf, heading: kepe,  vertical: level, gamma_deg: 0,  speed_mps: 45, max_nz: 1.5}
