# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm):
#   snakemake --executor slurm --profile profiles/slurm            (executor is also set below)
# Set slurm_partition (and, if your site needs one, slurm_account) below before the first run.
# Each simulation is one SLURM job with --cpus-per-task = run.threads of the study file, and
# --time / --mem from the rule's runtime (min) and mem_mb, estimated from grains x steps /
# throughput (config/sweep.yaml, resources:). Inside the job the run uses SLURM_CPUS_PER_TASK
# threads. See docs/study.md.
executor: slurm
jobs: 100                    # SLURM jobs queued or running at once
restart-times: 2             # retry a failed job twice; runtime and mem_mb double per attempt
latency-wait: 60             # seconds to wait for outputs to appear on a shared file system
keep-going: true             # a failed run does not stop the others (the summary then waits)
rerun-incomplete: true       # rerun jobs that an interrupted Snakemake left incomplete
printshellcmds: true
default-resources:
  slurm_partition: "CHANGE_ME"   # the partition to submit to: `sinfo -s` lists them
  # slurm_account: "CHANGE_ME"   # the account to charge, if your cluster requires one (sshare -U)
  mem_mb: 2000                   # for jobs without their own estimate (numba_cache, analyze_run)
  runtime: 20                    # minutes, idem
