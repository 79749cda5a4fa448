"""Thesis numbers file and table assembly."""

from __future__ import annotations

import pandas as pd

from meshae.studies.tables import assemble_table, load_thesis_numbers, write_table


def _cell(numbers, table, setting, model, metric="rec_err"):
    row = numbers[(numbers.table == table) & (numbers.setting == setting) & (numbers.model == model)
                  & (numbers.metric == metric)].iloc[0]
    return row["value"], row["std"]


def test_thesis_numbers_hold_the_design_table_and_table_7_1():
    numbers = load_thesis_numbers()
    assert _cell(numbers, "8.2", "horse", "cclb_ae") == ("0.1", "0.02")
    assert _cell(numbers, "8.2", "elephant", "spatial_cosma") == ("16.8", "0.9")
    assert _cell(numbers, "8.3", "faust_unknown_poses", "meshconv") == ("18.2", "2.2")
    assert _cell(numbers, "8.4", "truck", "spectral_cosma") == ("0.16", "0.01")
    assert _cell(numbers, "8.5", "syn", "coma") == ("4.1", "1.1")
    assert set(numbers[numbers.table == "8.5"]["scale"]) == {100}
    assert _cell(numbers, "7.1", "elephant", "remeshing", "vertex_wise_error") == ("0.41", "0.003")
    assert _cell(numbers, "7.1", "yaris", "remeshing", "hausdorff")[0] == "57.3"
    assert len(numbers[numbers.table == "7.1"]) == 14
    assert set(numbers["section"].dropna()) >= {"7.2.3", "8.2.1"}
    assert "–" not in set(numbers[numbers.table == "8.2"]["value"])  # MeshConv's elephant gap is an absent row
    assert numbers[(numbers.table == "8.2") & (numbers.model == "meshconv")]["setting"].tolist() == ["horse", "camel"]


def test_assemble_table_cells_thesis_column_and_missing_rows(tmp_path):
    summaries = [
        {"model": "pca", "seed": 0, "groups": {"syn": {"mean": 0.02}}},
        {"model": "fc_ae", "seed": 0, "groups": {"syn": {"mean": 0.010}}},
        {"model": "fc_ae", "seed": 1, "groups": {"syn": {"mean": 0.012}}},
        {"model": "fc_ae", "seed": 2, "groups": {"syn": {"mean": 0.014}}},
    ]
    frame = assemble_table(summaries, "8.5", ["syn"], ["pca", "fc_ae"], scale=100)
    assert list(frame.columns) == ["seeds", "syn", "syn (thesis)"]
    assert frame.loc["PCA", "syn"] == "2" and frame.loc["PCA", "syn (thesis)"] == "–"
    # mean 1.2, population std over the three seeds sqrt(((0.2)^2 * 2) / 3) = 0.163
    assert frame.loc["FC-AE", "syn"] == "1.2 ± 0.16" and frame.loc["FC-AE", "seeds"] == 3
    assert frame.loc["CoMA", "syn"] == "not run" and frame.loc["CoMA", "syn (thesis)"] == "4.1 ± 1.1"
    assert frame.loc["CCLB-AE", "syn (thesis)"] == "0.3 ± 0.1"
    csv_path, md_path = write_table(frame, tmp_path, "t", title="T", notes=["note one"])
    assert pd.read_csv(csv_path, index_col=0).loc["FC-AE", "syn"] == "1.2 ± 0.16"
    text = md_path.read_text()
    assert text.startswith("# T\n") and "| FC-AE" in text and "- note one" in text


def test_columns_map_to_thesis_settings_and_gallop_columns():
    summaries = [{"model": "pca", "seed": 0, "groups": {"horse": {"mean": 1.0}, "camel": {"mean": 2.0}}}]
    frame = assemble_table(summaries, "8.2", ["horse", "camel", "elephant"], ["pca"], include_thesis_models=False)
    assert list(frame.index) == ["PCA"] and frame.loc["PCA", "elephant"] == "–"
    beams = assemble_table([{"model": "pca", "seed": 0, "groups": {"beams": {"mean": 0.5}}}], "8.4", ["beams"],
                           ["pca"], thesis_columns={"beams": "truck"})
    assert beams.loc["CCLB-AE", "beams (thesis)"] == "0.03 ± 0.001"
    assert beams.loc["Spectral CoSMA rl=3", "beams (thesis)"] == "0.27 ± 0.01"
