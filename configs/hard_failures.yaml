# Are the hard scenarios' failures hard starts? The rules of the voronoi family (the wall margin and the PN
# endgame varied) and pn on the same 1000 initial conditions; scripts/failure_overlap.py then counts, per pair
# of methods, the episodes both fail against the count expected if their failures were independent, and the
# episodes some method captures (docs/results.md "Why the correction takes captures away on hard 5v2").
#   build/uavpursuit experiment --config configs/hard_failures.yaml --out out/hard_failures
#   python3 scripts/failure_overlap.py out/hard_failures/eval/hard_5v2      # and the other three
# Rules only (no training; `episodes` is unused): about a minute on two cores.
title: "uavpursuit: which hard-scenario starts the voronoi rules fail"
scenarios:
  - {name: hard_3v1_fan, file: scenarios/hard/3v1_fan.yaml, episodes: 1}
  - {name: hard_4v1_fan, file: scenarios/hard/4v1_fan.yaml, episodes: 1}
  - {name: hard_5v2, file: scenarios/hard/5v2.yaml, episodes: 1}
  - {name: hard_8v3, file: scenarios/hard/8v3.yaml, episodes: 1}
methods:
  - {name: voronoi500, algo: "voronoi:wall_inset_m=500"}
  - {name: voronoi, algo: voronoi}
  - {name: voronoi250, algo: "voronoi:wall_inset_m=250"}
  - {name: voronoi750, algo: "voronoi:wall_inset_m=750"}
  - {name: voronoi500nav4, algo: "voronoi:wall_inset_m=500,nav_constant=4"}
  - {name: voronoi500h1200, algo: "voronoi:wall_inset_m=500,handover_m=1200"}
  - {name: pn, algo: pn}
reference: voronoi500
seeds: [1]
eval: {episodes: 1000, seed: 777}
parallel_runs: 2
