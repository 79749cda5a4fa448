# Time-series prediction in a joint embedding (§9.2): Table 9.5 and Fig. 9.5 (target `table_9_5`).
#
#   timeseries_features  results/timeseries/features/<dataset>/<model>/<run>.npz   states of every
#                        simulation under one training run (cached per run)
#   timeseries_predict   results/timeseries/<table>/<dataset>/<model>/seed<k>/{per_step.csv,chosen.json}
#   timeseries_table     results/tables/<table>.{md,csv} + results/figures/<table>_fig_9_5_*.png
#                        (every config["external_tables"] entry naming timeseries.smk: table_9_5, ...)
#
# The training runs come from the generic train rule (conf/experiment/table_9_5.yaml names the
# dataset and models); the stage bodies are in meshae.run.timeseries_jobs.


rule timeseries_predict:
    input:
        unpack(lambda wildcards: {**_data_inputs(timeseries_run(wildcards)),
                                  "model": f"{timeseries_run(wildcards).run_dir}/model.pt"}),
        features=lambda wildcards: (f"{RESULTS}/timeseries/features/{wildcards.dataset}/{wildcards.model}/"
                                    f"{timeseries_run(wildcards).run_key}.npz"),
    output:
        chosen=f"{RESULTS}/timeseries/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/chosen.json",
        per_step=f"{RESULTS}/timeseries/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/per_step.csv",
    params:
        config_hash=timeseries_hash,
    log:
        f"{RESULTS}/logs/timeseries/{{table}}/{{dataset}}/{{model}}/seed{{seed}}.log",
    threads: config["threads"]["evaluate"]
    resources:
        mem_mb=8000,
        runtime=120,
    conda:
        "../../environment.yml"
    script:
        "../scripts/timeseries_predict.py"


rule timeseries_features:
    input:
        unpack(lambda wildcards: {**_data_inputs(train_spec(wildcards)), "model": f"{train_spec(wildcards).run_dir}/model.pt"}),
    output:
        f"{RESULTS}/timeseries/features/{{dataset}}/{{model}}/{{run}}.npz",
    wildcard_constraints:
        run="seed[0-9]+-[0-9a-f]+",
    params:
        table=lambda wildcards: train_spec(wildcards).table,
        seed=lambda wildcards: train_spec(wildcards).seed,
    log:
        f"{RESULTS}/logs/timeseries/features/{{dataset}}/{{model}}/{{run}}.log",
    threads: config["threads"]["evaluate"]
    resources:
        mem_mb=8000,
        runtime=30,
    conda:
        "../../environment.yml"
    script:
        "../scripts/timeseries_features.py"


rule timeseries_table:
    input:
        lambda wildcards: timeseries_predictions(wildcards.table),
    output:
        md=report(f"{RESULTS}/tables/{{table}}.md", category="Tables", labels={"table": "{table}", "format": "markdown"}),
        csv=report(f"{RESULTS}/tables/{{table}}.csv", category="Tables", labels={"table": "{table}", "format": "csv"}),
    wildcard_constraints:
        table=TIMESERIES_TABLE,
    params:
        config_hash=lambda wildcards: table_hash(wildcards.table),
    log:
        f"{RESULTS}/logs/tables/{{table}}.log",
    threads: 1
    conda:
        "../../environment.yml"
    script:
        "../scripts/timeseries_table.py"
