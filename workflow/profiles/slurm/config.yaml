# Snakemake profile for a SLURM cluster (Snakemake 7.19 or newer: its own SLURM executor).
#   snakemake -s workflow/Snakefile --profile workflow/profiles/slurm [target]
# Every job becomes one sbatch job with --cpus-per-task = the rule's threads (config threads for
# flow), -t runtime (minutes) and --mem mem_mb. Fill in the account and partition of your site
# below (or give them with --default-resources on the command line).
slurm: true
jobs: 100                 # sbatch jobs in the queue at once
latency-wait: 60          # seconds to wait for a shared file system to show an output
rerun-incomplete: true    # a job killed mid-way is run again (checkpoints are written atomically)
printshellcmds: true
default-resources:
  - runtime=30
  - mem_mb=1000
#  - slurm_account=YOUR_ACCOUNT
#  - slurm_partition=YOUR_PARTITION
