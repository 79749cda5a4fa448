"""The remeshing study's workflow plan (meshae.run.remesh_jobs), as Snakemake sees it."""

from __future__ import annotations

import pytest

from meshae.datasets.beams import COMPONENTS
from meshae.run import remesh_jobs


def test_table_7_1_plan_lists_every_gallop_animal_and_beams_component():
    shapes = remesh_jobs.remesh_shapes([], gallop_available=True)
    gallop = [(s, c) for d, s, c in shapes if d == "gallop"]
    assert gallop == [("horse", "gallop_horse"), ("camel", "gallop_camel"), ("elephant", "gallop_elephant")]
    beams = [s for d, s, _ in shapes if d == "beams"]
    assert beams == [c.name for c in COMPONENTS]
    without = remesh_jobs.remesh_shapes([], gallop_available=False)
    assert [d for d, _, _ in without] == ["beams"] * len(COMPONENTS)


def test_config_names_and_templates():
    assert remesh_jobs.remesh_config_name("gallop", "elephant") == "gallop_elephant"
    assert remesh_jobs.remesh_config_name("beams", COMPONENTS[0].name) == "beams"
    assert remesh_jobs.template_kind("gallop") == "reference"
    assert remesh_jobs.template_kind("beams") == "frame"
    with pytest.raises(ValueError, match="not a shape of Table 7.1"):
        remesh_jobs.remesh_config_name("gallop", "zebra")


def test_hash_is_stable_and_follows_only_what_the_job_depends_on():
    horse = remesh_jobs.remesh_hash("gallop", "horse")
    assert horse == remesh_jobs.remesh_hash("gallop", "horse")
    assert horse != remesh_jobs.remesh_hash("gallop", "elephant")  # other pipeline config
    moved = ["remesh.table.template_frame=3"]
    assert remesh_jobs.remesh_hash("gallop", "horse", moved) != horse
    # the frame stride only changes which frames are evaluated, not the remeshing
    assert remesh_jobs.remesh_hash("gallop", "horse", ["remesh.table.frame_stride=4"]) == horse


def test_unknown_stage_is_refused():
    with pytest.raises(ValueError, match="stage must be one of"):
        remesh_jobs.run_remesh_job(object(), "fit")
