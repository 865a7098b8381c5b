# Four quick runs (the test suite's sweep, tests/workflow): two refinement levels x two seeds of
# the translation-only medium sand model, about a second each.
runs:
  - scene: scenes/quartz_medium_t.toml
    seeds: [1, 2]
    refinement: [0, 1]
threads: 1
