# configs/archive/validated_5v2.yaml with two training seeds.
#   build/uavpursuit experiment --config configs/archive/validated_5v2_2seeds.yaml --out out/validated_5v2_2seeds
# (seed 1 is the same run as in configs/archive/validated_5v2.yaml: copying its runs/ in skips it)
extends: validated_5v2.yaml
title: "uavpursuit: 5v2 at the paper's budget, validated policy selection, two training seeds"
seeds: [1, 2]
