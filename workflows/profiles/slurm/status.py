#!/usr/bin/python3
"""Snakemake --cluster-status script for Slurm: prints running, success or failed for a job id.

Asks scontrol (works without Slurm's accounting database), then sacct (clusters with
accounting keep finished jobs there after scontrol forgets them); a job neither knows is
reported failed, with the reason on stderr, so that a sweep never waits forever.
"""
import subprocess
import sys

RUNNING = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED", "RESIZING", "STAGE_OUT"}


def state(job):
    r = subprocess.run(["scontrol", "show", "job", job], capture_output=True, text=True)
    if r.returncode == 0:
        for word in r.stdout.split():
            if word.startswith("JobState="):
                return word.split("=", 1)[1]
    r = subprocess.run(["sacct", "-n", "-X", "-P", "-o", "State", "-j", job], capture_output=True, text=True)
    if r.returncode == 0 and r.stdout.strip():
        return r.stdout.split()[0].split()[0]
    return None


def main():
    job = sys.argv[1].split(";")[0]  # sbatch --parsable prints "id" or "id;cluster"
    s = state(job)
    if s is None:
        print(f"status.py: Slurm knows no job {job}", file=sys.stderr)
        print("failed")
    elif s in RUNNING:
        print("running")
    elif s == "COMPLETED":
        print("success")
    else:
        print("failed")


if __name__ == "__main__":
    main()
