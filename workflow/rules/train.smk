# Stage 2: fit one (table, dataset, model, seed) run; logs it to MLflow.


rule train:
    input:
        unpack(run_inputs),
    output:
        model=f"{RESULTS}/train/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/model.pt",
        config=f"{RESULTS}/train/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/config.yaml",
        run=f"{RESULTS}/train/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/run.json",
    params:
        config_hash=lambda wildcards: run_spec(wildcards).config_hash,
    log:
        f"{RESULTS}/logs/train/{{table}}/{{dataset}}/{{model}}/seed{{seed}}.log",
    threads: config["threads"]["train"]
    resources:
        mem_mb=8000,
        runtime=240,
    conda:
        "../../environment.yml"
    script:
        "../scripts/train.py"
