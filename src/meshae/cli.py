"""Console scripts: ``meshae-prepare``, ``meshae-prepare-sr``, ``meshae-train``, ``meshae-evaluate``, ``meshae-table``.

Each is a thin Hydra wrapper (``@hydra.main`` on ``conf/config.yaml``) over one function of
:mod:`meshae.run.steps`, so every key can be overridden on the command line::

    meshae-train experiment=syn model=fc_ae train.seed=1 train.epochs=5
    meshae-train --cfg job            # print the composed config and exit

Expected failures (bad config, missing data, diverged training) end with exit code 1 and a
one-paragraph message instead of a traceback.
"""

from __future__ import annotations

import logging
import sys
from typing import Callable

__all__ = ["prepare", "prepare_sr", "train", "evaluate", "table"]

log = logging.getLogger("meshae")


def _entry(step: Callable) -> Callable[[], None]:
    import hydra
    from omegaconf import DictConfig

    from meshae.run.config import config_dir
    from meshae.run.schema import register_schemas

    register_schemas()

    @hydra.main(config_path=str(config_dir()), config_name="config", version_base=None)
    def main(cfg: DictConfig) -> None:
        from meshae.errors import MeshDataError
        from meshae.run.config import ConfigError
        from meshae.training.loop import TrainingDivergedError

        try:
            if step.__name__ == "table_step":
                from hydra.core.hydra_config import HydraConfig

                skip = ("experiment=", "+experiment=")
                overrides = [o for o in HydraConfig.get().overrides.task if not o.startswith(skip)]
                step(cfg, overrides=overrides)
            else:
                step(cfg)
        except (ConfigError, MeshDataError, TrainingDivergedError, FileNotFoundError, ValueError) as error:
            log.error("%s failed: %s", step.__name__, error)
            sys.exit(1)

    return main


def prepare() -> None:
    from meshae.run.steps import prepare_step

    _entry(prepare_step)()


def prepare_sr() -> None:
    from meshae.run.steps import prepare_sr_step

    _entry(prepare_sr_step)()


def train() -> None:
    from meshae.run.steps import train_step

    _entry(train_step)()


def evaluate() -> None:
    from meshae.run.steps import evaluate_step

    _entry(evaluate_step)()


def table() -> None:
    from meshae.run.steps import table_step

    _entry(table_step)()
