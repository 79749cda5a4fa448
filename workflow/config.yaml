# Snakemake configuration of meshae's workflow (validated by schemas/config.schema.yaml).
# Change a value here or with `snakemake --config key=value`.

# Where every output goes (rules write results/<stage>/...; logs under results/logs/).
results: results

# Default target (`snakemake -c2`): the main job's tables. Tables whose real meshes are
# absent (GALLOP without the shared data folder) are skipped with a message.
main_tables: [syn, beams, gallop]

# `snakemake -c2 thesis`: every thesis table (each is also a target of its own name).
thesis_tables: [table_8_2, table_8_3, table_8_4, table_8_5, table_8_6, table_8_7]

# Hydra overrides applied to every run, e.g. ["train.device=cuda", "train.epochs=5"].
# They enter the runs' config hashes: changed values re-run exactly the affected stages.
overrides: []

# Threads per job of each stage (torch intra-op threads of train / evaluate).
threads:
  prepare: 1
  train: 1
  evaluate: 1
  table: 1

# Tables produced by other rule files (name: rule file in workflow/rules/); the generic
# reconstruction `table` rule leaves them alone and `thesis` builds them when the file exists.
external_tables:
  table_7_1: remesh.smk
  table_9_5: timeseries.smk
  table_9_5_cosma_reduced: timeseries.smk
  table_8_10: convergence.smk
