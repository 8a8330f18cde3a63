# resolved experiment configuration (a rerun into this directory must match it)
eval: {episodes: 1000, seed: 777}
seeds: [1]
budget_scale: 1
scenarios:
  - {name: hard_3v1_fan, episodes: 1}
  - {name: hard_4v1_fan, episodes: 1}
  - {name: hard_5v2, episodes: 1}
  - {name: hard_8v3, episodes: 1}
methods:
  - name: voronoi500
    algo: voronoi:wall_inset_m=500
  - name: voronoi
    algo: voronoi
  - name: voronoi250
    algo: voronoi:wall_inset_m=250
  - name: voronoi750
    algo: voronoi:wall_inset_m=750
  - name: voronoi500nav4
    algo: voronoi:wall_inset_m=500,nav_constant=4
  - name: voronoi500h1200
    algo: voronoi:wall_inset_m=500,handover_m=1200
  - name: pn
    algo: pn
# not in Resolved()
title: "uavpursuit: which hard-scenario starts the voronoi rules fail"
reference: voronoi500
parallel_runs: 2
scenario_files:
  - scenarios/hard/3v1_fan.yaml
  - scenarios/hard/4v1_fan.yaml
  - scenarios/hard/5v2.yaml
  - scenarios/hard/8v3.yaml
