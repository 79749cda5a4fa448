"""The Snakemake workflow: lint-clean, the default target's DAG, and a tiny real run
(smoke target) whose second run does nothing and whose config changes re-run only what
depends on them."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest

from meshae.paths import project_root

ROOT = project_root()
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--nolock"]  # --nolock: a user's run may hold the repo's lock


def snakemake(*args: str, timeout: int = 300, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*SNAKEMAKE, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                          env=None if env is None else {**os.environ, **env})


def planned_jobs(output: str) -> dict[str, int]:
    """``{rule: count}`` from the "Job stats" block of a (dry) run."""
    stats = output.split("Job stats:", 1)
    if len(stats) == 1:
        return {}
    jobs = {}
    for line in stats[1].splitlines()[3:]:
        match = re.match(r"^(\S+)\s+(\d+)$", line.strip())
        if not match:
            break
        if match.group(1) != "total":
            jobs[match.group(1)] = int(match.group(2))
    return jobs


def test_lint_is_clean():
    result = snakemake("--lint")
    output = result.stdout + result.stderr
    offenders = sorted(set(re.findall(r"^Lints for (?:snakefile (\S+):|rule \S+ \(line \d+, (\S+)\))", output, re.M)))
    assert result.returncode == 0, f"lints in {sorted({a or b for a, b in offenders})}:\n{output[-4000:]}"
    assert "Congratulations, your workflow is in a good condition!" in output


def test_dry_run_of_the_default_target(tmp_path):
    result = snakemake("-n", "--config", f"results={tmp_path}")
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    jobs = planned_jobs(output)
    gallop = 0 if "skipping table gallop" in output else 1
    # SYN: PCA and patch PCA once + FC-AE x 3 seeds (patch PCA on SYN's native SR collection);
    # BEAMS: PCA once + FC-AE x 3 seeds; GALLOP: PCA once (when its data are present)
    assert jobs == {"prepare": 2 + gallop, "prepare_sr": 1, "train": 9 + gallop, "evaluate": 9 + gallop,
                    "table": 2 + gallop, "all": 1}
    for table in ("syn", "beams"):
        assert f"{tmp_path}/tables/{table}.md" in output


def test_dry_run_of_thesis_leaves_external_tables_to_their_rule(tmp_path):
    result = snakemake("-n", "thesis", "--config", f"results={tmp_path}")
    output = result.stdout + result.stderr
    assert result.returncode == 0 and "Error" not in output, output[-3000:]
    jobs = planned_jobs(output)
    assert jobs["thesis"] == 1 and jobs["table"] >= 2  # table_8_4 and table_8_5 need no real data
    if (ROOT / "workflow/rules/remesh.smk").exists():
        assert jobs.get("table_7_1_md") == 1 and "table_7_1" not in {k for k in jobs if k == "table"}
    assert jobs.get("convergence_table") == 1 and f"{tmp_path}/tables/table_8_10.md" in output


def test_schema_rejects_a_wrong_workflow_config_key():
    result = snakemake("-n", "--config", "result=elsewhere")
    assert result.returncode != 0 and "result" in result.stdout + result.stderr


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    """The results folder of one real `snakemake -c2 smoke` run, and that run's job counts."""
    results = tmp_path_factory.mktemp("smoke-results")
    first = snakemake("-c2", "smoke", "--config", f"results={results}", timeout=600)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    return results, planned_jobs(first.stdout + first.stderr)


@pytest.mark.slow
def test_smoke_run_then_nothing_to_do_then_only_affected_jobs(smoke_run):
    tmp_path, first_jobs = smoke_run
    assert first_jobs == {"prepare": 1, "train": 2, "evaluate": 2, "table": 1, "smoke": 1}
    table = (tmp_path / "tables/smoke.md").read_text()
    assert "| PCA" in table and "| FC-AE" in table
    (log,) = tmp_path.glob("logs/train/syn_tiny/fc_ae/seed0-*.log")
    assert log.read_text().count("trained fc_ae on syn_tiny") == 1
    summary = json.loads((tmp_path / "evaluate/smoke/syn_tiny/pca/seed0/summary.json").read_text())
    assert summary["groups"]["syn_tiny"]["n_shapes"] == 9

    again = snakemake("-c2", "smoke", "--config", f"results={tmp_path}")
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr

    def planned(*overrides: str) -> dict[str, int]:
        value = "[" + ",".join(f'"{o}"' for o in overrides) + "]"
        result = snakemake("-n", "smoke", "--config", f"results={tmp_path}", f"overrides={value}")
        assert result.returncode == 0, result.stderr[-3000:]
        return planned_jobs(result.stdout + result.stderr)

    # the optimizer setting re-trains the FC-AE only (closed-form PCA does not depend on it)
    assert planned("train.epochs=3") == {"train": 1, "evaluate": 1, "table": 1, "smoke": 1}
    # a table setting re-builds the table only; a dataset parameter re-runs everything
    assert planned("table.title=renamed") == {"table": 1, "smoke": 1}
    assert planned("dataset.params.noise_std=0.2") == {"prepare": 1, "train": 2, "evaluate": 2, "table": 1, "smoke": 1}


@pytest.mark.slow
def test_a_new_table_sharing_finished_runs_does_not_retrain_them(smoke_run, tmp_path):
    """A table added beside smoke with the same runs, named to sort before it (the first planning
    table in sorted order names a new run): its target evaluates smoke's runs without training,
    and smoke's own train jobs keep their params (no "Params have changed" retraining)."""
    results, _ = smoke_run
    conf = tmp_path / "conf"
    shutil.copytree(ROOT / "conf", conf)
    (conf / "experiment/shared_smoke.yaml").write_text(
        "# @package _global_\ndefaults:\n  - smoke\n  - _self_\ntable:\n  name: shared_smoke\n")
    env = {"MESHAE_CONF_DIR": str(conf)}
    shared = snakemake("-n", "shared_smoke", "--config", f"results={results}", env=env)
    assert shared.returncode == 0, shared.stdout[-3000:] + shared.stderr[-3000:]
    assert planned_jobs(shared.stdout + shared.stderr) == {"evaluate": 2, "table": 1, "shared_smoke": 1}
    again = snakemake("-n", "smoke", "--config", f"results={results}", env=env)
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr, again.stdout[-3000:]


def test_remesh_folder_target_needs_its_folder_and_plans_one_job(tmp_path):
    missing = snakemake("-n", "remesh_folder", "--config", f"results={tmp_path}")
    assert missing.returncode != 0 and "remesh_folder=PATH" in missing.stdout + missing.stderr
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    (meshes / "tetra.off").write_text("OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n")
    planned = snakemake("-n", "remesh_folder", "--config", f"results={tmp_path}", f"remesh_folder={meshes}",
                        "remesh_folder_config=tiny")
    output = planned.stdout + planned.stderr
    assert planned.returncode == 0, output
    assert planned_jobs(output) == {"remesh_folder": 1}
