"""Thesis numbers file and table assembly."""

from __future__ import annotations

import re

import pandas as pd
import pytest

from meshae.paths import project_root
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


# (table id in thesis_numbers.csv, caption as it opens its line in the thesis text)
_CAPTIONS = {"8.6": "Table 8.6:", "8.7": "Table 8.7:", "8.8": "Table 8.8:", "8.9": "Table 8.9:",
             "8.10": "Table 8.10:", "fig8.11": "Figure 8.11:"}


def test_thesis_numbers_hold_tables_8_6_to_8_10_and_figure_8_11():
    numbers = load_thesis_numbers()  # raises on a repeated (table, setting, model, metric)
    assert not numbers.duplicated(["table", "setting", "model", "metric"]).any()
    counts = numbers.groupby("table").size().to_dict()
    assert {t: counts.get(t, 0) for t in _CAPTIONS} == {"8.6": 6, "8.7": 18, "8.8": 12, "8.9": 4, "8.10": 6,
                                                         "fig8.11": 9}
    # 8.6: elephant left out of training, tested only
    assert _cell(numbers, "8.6", "elephant", "spectral_cosma") == ("24.1", "0.25")
    assert _cell(numbers, "8.6", "horse", "spatial_cosma") == ("1.5", "0.130")
    assert _cell(numbers, "8.6", "camel", "spatial_cosma") == ("4.1", "0.37")
    # 8.7: <test>_from_<train>; the merged FAUST training cell covers horse, camel and elephant
    assert _cell(numbers, "8.7", "faust_from_gallop", "spatial_cosma") == ("72.9", "20.6")
    assert _cell(numbers, "8.7", "elephant_from_faust", "spectral_cosma") == ("25.5", "0.50")
    assert _cell(numbers, "8.7", "truck_from_faust", "spatial_cosma") == ("7.2", "4.2")
    assert _cell(numbers, "8.7", "yaris_from_faust", "spatial_cosma") == ("12.1", "11.0")
    assert set(numbers[numbers.table == "8.7"]["model"]) == {"spatial_cosma", "spectral_cosma"}
    # 8.8: unsupervised p2p maps
    assert _cell(numbers, "8.8", "faust_unknown_poses", "global_pooling") == ("394.6", "162.1")
    assert _cell(numbers, "8.8", "elephant", "cclb_ae") == ("11.5", "0.4")
    assert _cell(numbers, "8.8", "truck", "cclb_ae") == ("0.09", "0.02")
    # 8.9: FAUST unknown individuals, no std printed
    assert _cell(numbers, "8.9", "faust_unknown_individuals", "cclb_ae_wo_spectral_pooling")[0] == "19.6"
    assert _cell(numbers, "8.9", "faust_unknown_individuals", "cclb_ae")[0] == "0.7"
    assert numbers[numbers.table == "8.9"]["std"].isna().all()
    # Figure 8.11: FAUST unknown poses; the spatial K = 4 cell is "-", an absent row
    assert _cell(numbers, "fig8.11", "faust_unknown_poses", "spatial_cosma_hr8")[0] == "7.29"
    assert _cell(numbers, "fig8.11", "faust_unknown_poses", "spectral_cosma")[0] == "1.02"
    assert "spatial_cosma_k4" not in set(numbers[numbers.table == "fig8.11"]["model"])
    # 8.10: runtimes (seconds) and the percent excess of the 50-epoch over the 150-epoch training MSE
    assert _cell(numbers, "8.10", "gallop", "spatial_cosma", "train_seconds_per_epoch")[0] == "19.2"
    assert _cell(numbers, "8.10", "gallop", "cclb_ae", "train_seconds_per_epoch")[0] == "9.7"
    assert _cell(numbers, "8.10", "gallop", "spectral_cosma", "train_mse_50_vs_150_epochs_percent")[0] == "6"
    assert set(numbers[numbers.table.isin(list(_CAPTIONS))]["scale"]) == {1}

    thesis = project_root().parent / "shared" / "thesis.txt"
    if not thesis.is_file():
        pytest.skip(f"thesis text not found at {thesis}")
    text = thesis.read_text()
    for table, caption in _CAPTIONS.items():
        at = text.index("\n" + caption)
        assert text.count("\n" + caption) == 1
        block = text[max(0, at - 1500):at]  # the plain-text table sits right above its caption
        for _, row in numbers[numbers.table == table].iterrows():
            printed = row["value"] if pd.isna(row["std"]) else f"{row['value']} ± {row['std']}"
            if row["metric"].endswith("_percent"):
                printed += "%"
            # the whole printed cell, not a piece of a longer number ("0.7" inside "10.7")
            assert re.search(r"(?<![\d.])" + re.escape(printed) + r"(?!\d)", block), (table, row["setting"],
                                                                                   row["model"], printed)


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
    uneven = assemble_table(
        [{"model": "coma", "seed": seed, "groups": {"horse": {"mean": 1.0 + seed}}} for seed in range(3)]
        + [{"model": "coma", "seed": 1, "groups": {"camel": {"mean": 5.0}}}],
        "8.2", ["horse", "camel", "elephant"], ["coma"], include_thesis_models=False)
    assert uneven.loc["CoMA", "horse"] == "2 ± 0.82" and uneven.loc["CoMA", "camel"] == "5 (1 of 3 runs)"
    assert uneven.loc["CoMA", "elephant"] == "–"
    beams = assemble_table([{"model": "pca", "seed": 0, "groups": {"beams": {"mean": 0.5}}}], "8.4", ["beams"],
                           ["pca"], thesis_columns={"beams": "truck"})
    assert beams.loc["CCLB-AE", "beams (thesis)"] == "0.03 ± 0.001"
    assert beams.loc["Spectral CoSMA rl=3", "beams (thesis)"] == "0.27 ± 0.01"
