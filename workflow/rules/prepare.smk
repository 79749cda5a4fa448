# Stage 1: a dataset config -> a prepared mesh collection (npz + JSON per sequence).


rule prepare:
    output:
        f"{RESULTS}/prepare/{{dataset}}/index.json",
    params:
        config_hash=lambda wildcards: prepare_hash(wildcards.dataset),
    log:
        f"{RESULTS}/logs/prepare/{{dataset}}.log",
    threads: config["threads"]["prepare"]
    resources:
        mem_mb=4000,
        runtime=30,
    conda:
        "../../environment.yml"
    script:
        "../scripts/prepare.py"
