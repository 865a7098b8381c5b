# The paper's Table 2 study (docs/validation.md): its ten models, seeds 1-5, refinement as in
# the scene files (1, the paper's "detail level two"). ~6 min on 2 cores with -j 1 and threads 2.
runs:
  - scene: scenes/quartz_medium_t.toml
    seeds: 1-5
  - scene: scenes/quartz_medium_tr.toml
    seeds: 1-5
  - scene: scenes/quartz_medium_trs.toml
    seeds: 1-5
  - scene: scenes/quartz_fine_medium_t.toml
    seeds: 1-5
  - scene: scenes/quartz_fine_medium_tr.toml
    seeds: 1-5
  - scene: scenes/quartz_fine_medium_trs.toml
    seeds: 1-5
  - scene: scenes/quartz_silt_fine_medium_tr.toml
    seeds: 1-5
  - scene: scenes/quartz_feldspar_medium_tr.toml
    seeds: 1-5
  - scene: scenes/quartz_feldspar_medium_trs.toml
    seeds: 1-5
  - scene: scenes/quartz_feldspar_mica_medium_trs.toml
    seeds: 1-5
threads: 2
