# Why the learner's hard-speed policy collapses (docs/results.md, "Why the hard-speed policy collapses"):
# configs/hard_curriculum.yaml's mappo_brnn (speed curriculum 0.6 -> 1 over 6000 episodes, 8000 episodes,
# validated on the hard file) as it is, without the entropy bonus (`ppo.entropy_coef: 0`), and without the
# bonus with the ramp ending at 0.9 of the hard speed (`curriculum.evader_speed_end: 0.9`: never trained at
# the speed it is validated and evaluated at), and with the bonus but the policy's std held in [0.2, 0.61]
# (`ppo.log_std_min: -1.6, log_std_max: -0.5`; 0.61 is the initial std), and as it is with the
# encirclement term potential-based (`reward: {encircle_shaping: potential}`: no income for loitering near an
# uncaptured evader), and as it is with the ramp success-gated (`curriculum: {success_gate: 0.7}`: the evader
# speeds up only while 70 % of the last 200 training episodes capture) and the same without communication
# (`comm_layer: none`), beside voronoi, the best rule there. Read the runs' learner.csv with `uavpursuit plot learner`.
#   build/uavpursuit experiment --config configs/hard_collapse.yaml --out out/hard_collapse
# Restartable; 21 training runs of 17-45 min each on one core, two at a time.
title: "uavpursuit: the hard-speed collapse of mappo_brnn, hard 3v1 fan, evader-speed curriculum"
scenarios:
  - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml, episodes: 8000}
methods:
  - {name: mappo_brnn, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000}}}
  - {name: mappo_brnn_no_entropy, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000},
                 ppo: {entropy_coef: 0.0}}}
  - {name: mappo_brnn_no_entropy_end09, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000,
                              evader_speed_end: 0.9},
                 ppo: {entropy_coef: 0.0}}}
  - {name: mappo_brnn_std_bounded, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000},
                 ppo: {log_std_min: -1.6, log_std_max: -0.5}}}
  - {name: mappo_brnn_potential, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000},
                 reward: {encircle_shaping: potential}}}
  - {name: mappo_brnn_gated, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000,
                              success_gate: 0.7, gate_window: 200}}}
  - {name: mappo_brnn_gated_nocomm, algo: mappo_brnn, config: configs/mappo_brnn.yaml,
     overrides: {checkpoint_every_episodes: 1000, validation: {every_episodes: 500, episodes: 200},
                 curriculum: {enabled: true, start_fraction: 1.0, evader_speed_start: 0.6, episodes: 6000,
                              success_gate: 0.7, gate_window: 200},
                 comm_layer: none}}
  - {name: voronoi, algo: voronoi}
reference: mappo_brnn_no_entropy
seeds: [1, 2, 3]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
