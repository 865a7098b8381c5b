# Snakemake profile for a Slurm cluster (Snakemake 7.19+ has Slurm support built in): one job per
# settle3d run, threads and memory from the rules (mem_mb from workflows/sweep.py's estimate).
# Use: snakemake -s workflows/Snakefile --configfile SWEEP.yaml --profile workflows/profiles/slurm
slurm: true
jobs: 100
latency-wait: 60
rerun-incomplete: true
default-resources:
  - runtime=120
