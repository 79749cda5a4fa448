# Stage 2: fit one run (dataset, model, seed<k>-<train config hash>); logs it to MLflow. Runs are
# named by their config, not by a table, so tables with identical runs share them.


rule train:
    input:
        unpack(train_inputs),
    output:
        model=f"{RESULTS}/train/{{dataset}}/{{model}}/{{run}}/model.pt",
        config=f"{RESULTS}/train/{{dataset}}/{{model}}/{{run}}/config.yaml",
        run=f"{RESULTS}/train/{{dataset}}/{{model}}/{{run}}/run.json",
    wildcard_constraints:
        run="seed[0-9]+-[0-9a-f]+",
    params:
        config_hash=lambda wildcards: train_spec(wildcards).config_hash,
        table=lambda wildcards: train_spec(wildcards).table,
        seed=lambda wildcards: train_spec(wildcards).seed,
    log:
        f"{RESULTS}/logs/train/{{dataset}}/{{model}}/{{run}}.log",
    threads: config["threads"]["train"]
    resources:
        mem_mb=8000,
        runtime=240,
    conda:
        "../../environment.yml"
    script:
        "../scripts/train.py"
