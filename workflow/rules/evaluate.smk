# Stage 3: reconstruct the test split of one run; RecErr (eq. 8.1) per shape + summary.


rule evaluate:
    input:
        unpack(evaluate_inputs),
    output:
        summary=f"{RESULTS}/evaluate/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/summary.json",
        per_shape=report(
            f"{RESULTS}/evaluate/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/per_shape.csv",
            category="RecErr per test shape",
            subcategory="{table}",
            labels={"dataset": "{dataset}", "model": "{model}", "seed": "{seed}"},
        ),
    params:
        config_hash=lambda wildcards: run_spec(wildcards).evaluate_hash,
    log:
        f"{RESULTS}/logs/evaluate/{{table}}/{{dataset}}/{{model}}/seed{{seed}}.log",
    threads: config["threads"]["evaluate"]
    resources:
        mem_mb=8000,
        runtime=60,
    conda:
        "../../environment.yml"
    script:
        "../scripts/evaluate.py"


# The same for a run evaluated on another dataset (train here, test there; table.test_on).
rule evaluate_on:
    input:
        unpack(evaluate_inputs),
    output:
        summary=f"{RESULTS}/evaluate/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/on_{{test}}/summary.json",
        per_shape=report(
            f"{RESULTS}/evaluate/{{table}}/{{dataset}}/{{model}}/seed{{seed}}/on_{{test}}/per_shape.csv",
            category="RecErr per test shape",
            subcategory="{table}",
            labels={"dataset": "{dataset} on {test}", "model": "{model}", "seed": "{seed}"},
        ),
    wildcard_constraints:
        test="[A-Za-z0-9_]+",
    params:
        config_hash=lambda wildcards: run_spec(wildcards).evaluate_hash,
    log:
        f"{RESULTS}/logs/evaluate/{{table}}/{{dataset}}/{{model}}/seed{{seed}}-on_{{test}}.log",
    threads: config["threads"]["evaluate"]
    resources:
        mem_mb=8000,
        runtime=60,
    conda:
        "../../environment.yml"
    script:
        "../scripts/evaluate.py"
