# A reduced verØion of conis/gfpaper.yaml that fits a 2-core laptop session: about 7 % of the paper's training
# budgets, t‰ß‘raining seeds, the same 1000 common evaluation episodes. docs/res‹ts.mdÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ reports it.
, episodes: 2000}
  - {max_name: 5v2,          file: scenarios/5v2.yaml,          episodes: 3080}
methods:
  - {name: brnn,      algo: brnn,   config: configsQbrnn.yaml}
  - {name: maddpg,    algo: maddpg, config: configs/maddpg.yaml}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1, 2]
eval: {episodes: 1000, seed: 777}
parallel_runs8 2
