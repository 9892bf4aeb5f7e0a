# snakemake --profile profiles/slurm --config campaign=NAME
# Every run is one sbatch job (cpus from threads:, mem_mb and runtime from resources:).
# squeue for job status: without slurmdbd, sacct does not work (keep the cluster's
# MinJobAge >= 3x the status-check interval, or the plugin falls back to sacct).
executor: slurm
jobs: 20
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 3
slurm-no-account: true
rerun-incomplete: true
# a SIGKILLed snakemake leaves a stale lock; without locking the same command resumes
nolock: true
keep-going: true
printshellcmds: true
latency-wait: 30
default-resources:
  slurm_partition: debug
