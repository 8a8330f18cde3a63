# The paper's 3v1_fan (scenarios/3v1_fan.yaml, unchanged but for name, description and `randomize:`) at one
# fixed evader speed scale: a degenerate range (docs/design.md "Domain randomization"). SI units, degrees.
name: 3v1_fan_speed_x1.7
description: The 3v1 fan with the evader's speeds scaled by exactly 1.7 (evaluation at a fixed scale).
teams: {pursuers: 3, evaders: 1}
time:
  dt_s: 0.05                # RK4 step
  decision_interval_s: 0.25 # policy/autopilot period (5 substeps)
  time_limit_s: 120
rules:
  capture_radius_m: 60
  collision_radius_m: 3
  remove_collided: true
arena: {half_width_m: 6000, altitude_floor_m: 0, ceiling_m: 4000}
pursuer_type:
  min_speed_mps: 35
  max_speed_mps: 100
  min_nx: -0.5
  max_nx: 0.6
  max_nz: 6
  max_bank_deg: 75
  max_gamma_deg: 35
  max_bank_rate_dps: 120
evader_type:
  min_speed_mps: 30
  max_speed_mps: 65
  min_nx: -0.5
  max_nx: 0.5
  max_nz: 5
  max_bank_deg: 78
  max_gamma_deg: 35
  max_bank_rate_dps: 150
autopilot: {turn_gain_ps: 1.5, speed_gain_ps: 0.5}
initial:
  evaders:
    center_m: [0, 0, 1500]
    jitter_m: [300, 300, 150]
    spacing_m: 0
    heading_deg: [-180, 180]
    speed_mps: [45, 55]
  pursuers:
    formation: fan
    fan_placements: [ahead, behind]   # one chosen uniformly per episode
    fan_spread_deg: 60
    distance_m: [1200, 2200]
    altitude_offset_m: [-150, 150]
    position_jitter_m: 100
    heading_jitter_deg: [-20, 20]
    speed_mps: [60, 70]
evader_policy:
  wall_margin_m: 800
  levels:   # Table 1: first level with d < below_m applies (d = distance to the nearest live pursuer)
    - {name: critical, below_m: 250,  heading: break, vertical: away,  gamma_deg: 20, speed_mps: 40, max_nz: 5, break_offset_deg: 90}
    - {name: high,     below_m: 1000, heading: flee,  vertical: away,  gamma_deg: 10, speed_mps: 65, max_nz: 4}
    - {name: medium,   below_m: 3000, heading: flee,  vertical: level, gamma_deg: 0,  speed_mps: 55, max_nz: 2}
    - {name: low,      below_m: .inf, heading: keep,  vertical: level, gamma_deg: 0,  speed_mps: 45, max_nz: 1.5}
randomize:   # a degenerate range: every episode at exactly this scale
  evader_speed_scale: [1.7, 1.7]
