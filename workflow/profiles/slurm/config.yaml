# SLURM cluster (snakemake-executor-plugin-slurm):
#   snakemake --workflow-profile workflow/profiles/slurm
# Adjust the account/partition and the GPU request to your cluster. Each train/evaluate job
# asks for its rule's resources (mem_mb, runtime in minutes); threads become cpus_per_task.
executor: slurm
jobs: 50
keep-going: true
rerun-incomplete: true
retries: 1
latency-wait: 60
show-failed-logs: true
default-resources:
  slurm_account: "your_account"
  slurm_partition: "cpu"
  mem_mb: 8000
  runtime: 120
  cpus_per_task: 1
set-resources:
  train:
    slurm_partition: "gpu"
    gres: "gpu:1"
    runtime: 240
  evaluate:
    runtime: 60
