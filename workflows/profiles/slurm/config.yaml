# Snakemake profile for Slurm: one sbatch job per settle3d run (settle + analyze, the group "pack"), cores and
# memory from the rules (mem_mb: workflows/sweep.py's estimate), job state from scontrol/sacct
# (status.py, beside this file), so it also works where Slurm keeps no accounting database.
# Use: snakemake -s workflows/Snakefile --configfile SWEEP.yaml --profile $PWD/workflows/profiles/slurm
# (an absolute path: Snakemake runs status.py from the working directory)
# Clusters with accounting can use Snakemake's own `--slurm` instead (it needs sacct/sacctmgr).
cluster: "sbatch --parsable --job-name=s3d-{name} --cpus-per-task={threads} --mem={resources.mem_mb} --output=slurm-%j.out"
cluster-status: "status.py"  # beside this file (Snakemake resolves it in the profile)
cluster-cancel: "scancel"
jobs: 100
latency-wait: 60
max-status-checks-per-second: 2
rerun-incomplete: true
