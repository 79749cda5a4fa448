# The Snakemake report: `snakemake --report results/report.html report_all` after
# `snakemake -c2 report_all` (or `... results/report/figures/<table>` for one table). It holds
# the tables (rule table: markdown + csv), the per-shape CSVs (rule evaluate), the figures of
# every run (this file) and the rule graph.
#
#   report_figures  results/report/figures/<table>/<dataset>-<model>-seed<k>-<figure>.png
#                   the loss curve of each run (train writes <run dir>/figures/loss_curve.png) and
#                   its error maps (evaluate writes <eval dir>/figures/error_map_<sequence>.png),
#                   copied: train and evaluate draw their figures as a side effect (a plotting
#                   failure must not cost a run), and declaring them outputs of those rules would
#                   re-run every run made before the figures existed. A run without figures is
#                   listed in the job's log.
#   report_all      target: the main job's tables (config["main_tables"]) with their figures


rule report_figures:
    input:
        unpack(report_figure_inputs),
    output:
        report(
            directory(f"{RESULTS}/report/figures/{{table}}"),
            patterns=[REPORT_FIGURE_PATTERN],
            category="Figures",
            subcategory="{table}",
            labels={"dataset": "{dataset}", "model": "{model}", "seed": "{seed}", "figure": "{figure}"},
        ),
    wildcard_constraints:
        table=RECONSTRUCTION_TABLE,
    log:
        f"{RESULTS}/logs/report/figures/{{table}}.log",
    threads: 1
    run:
        collect_report_figures(wildcards.table, output[0], log[0])


rule report_all:
    input:
        lambda wildcards: expand(
            f"{RESULTS}/report/figures/{{table}}", table=available_tables(config["main_tables"])
        ),
