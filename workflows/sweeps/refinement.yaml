# What accuracy costs (docs/accuracy.md) as a sweep: quartz medium sand tr at levels 0-4, seeds 1-5.
runs:
  - scene: scenes/quartz_medium_tr.toml
    seeds: 1-5
    refinement: [0, 1, 2, 3, 4]
threads: 2
