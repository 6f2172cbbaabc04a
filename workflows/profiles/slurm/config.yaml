# Snakemake profile of a Slurm site: the one file a site edits (copy it, point
# `hydrosph study ... --executor slurm --site-profile DIR` or HYDROSPH_SLURM_PROFILE at
# the folder). Each run's four stages are submitted as one job (group "run").
executor: slurm
jobs: 50
# Many sites run Slurm without its accounting database, where `sacct` fails and the
# plugin's default status polling would hang: ask squeue instead.
slurm-status-command: squeue
slurm-no-account: true
slurm-init-seconds-before-status-checks: 2
latency-wait: 10
default-resources:
  # slurm_partition: gpu      # the site's GPU partition
  runtime: 60                 # minutes; a study's execution.runtime_min overrides solves
  mem_mb: 4000
# Per-rule additions, e.g. a GPU type or constraint for the solves:
# set-resources:
#   solve:
#     slurm_extra: "'--constraint=h100'"
