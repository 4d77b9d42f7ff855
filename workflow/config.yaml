# Configuration of workflow/Snakefile: a wear lifespan of ensemble windows, and a parameter
# sweep. Paths are relative to the repository (wearstep, case) or to the working directory of
# snakemake (out). Override a key with `--config key=value` or a file with `--configfile`.

# The wearstep binary and the case; `overrides` are --set section.key=value for init.
wearstep: build/wearstep
case: cases/mini.ini
overrides: []

# The lifespan: `windows` wear windows, each an ensemble of `members` forks of the window's start
# (wearstep fork --seed), run side by side (wearstep flow, one job each) and pooled before the
# erosion (wearstep erode). Member k (1..members) of window w (1..windows) gets the seed
# seed_base + (w - 1) * members + (k - 1); with one member there is no seed (and no shortened
# window), so the chain is the same bits as `wearstep step` from step 0.
windows: 8
members: 2
seed_base: 1
# Revolutions of each member's window (time.window_revolutions of the forks): null keeps the
# case's. The pooled window covers members x this.
member_window_revolutions: null

# Threads of each flow job (and of init); the cores a run uses are `snakemake -c N`, so N / threads
# members run at once. Results do not depend on it.
threads: 1
# For a cluster (workflow/profiles/slurm): minutes and MiB a flow job may take.
flow_runtime_min: 120
flow_mem_mb: 2000

# Where the checkpoints and figures go (relative to the working directory).
out: results/mini

# The sweep target (`snakemake sweep`): one branch per value of `key`, from step `from_step` of
# the lifespan above (so every branch shares its alpha), `windows` ensemble windows each; then a
# comparison table and figure. start: fork for keys a fork may change (contact.friction,
# contact.restitution, blade.rpm, ...), init for keys the state was built with (clearances,
# particle sizes: blade.floor_clearance_m, particles.d_min_m, ...), which start a new run with the
# lifespan's coefficient given (wear.alpha_m3_per_W under the per-area law, else wear.alpha_m_per_W).
sweep:
  key: contact.friction
  values: [0.3, 0.5]
  start: fork
  from_step: 1
  windows: 2
