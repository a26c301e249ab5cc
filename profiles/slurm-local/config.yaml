# Profile for the one-node test cluster of scripts/slurm-up.sh (docs/slurm-local.md):
#   scripts/slurm-up.sh
#   timeout -k 30 900 snakemake --profile profiles/slurm-local --configfile config/smoke.yaml
# Same as profiles/slurm, plus what a cluster without accounting (no slurmdbd) needs: the plugin
# must poll with squeue (with sacct it waits forever without a message) and make its first status
# check early (<= MinJobAge / 3 = 100 s, else it falls back to sacct). No slurm_account: the plugin
# would check it with sacctmgr, which needs accounting.
executor: slurm
jobs: 4
restart-times: 0             # in a test, a failure must show at once
latency-wait: 10
printshellcmds: true
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 10
slurm-no-account: true
default-resources:
  slurm_partition: local
  mem_mb: 1000
  runtime: 10
