# configs/archive/validated_3v1.yaml with two training seeds.
#   build/uavpursuit experiment --config configs/archive/validated_3v1_2seeds.yaml --out out/validated_3v1_2seeds
# (seed 1 of every run is the same run as in configs/archive/validated_3v1.yaml: copying its runs/ in skips them)
extends: validated_3v1.yaml
title: "uavpursuit: 3v1 at the paper's budget, validated policy selection, two training seeds"
seeds: [1, 2]
