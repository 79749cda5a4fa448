"""Console scripts: ``meshae-prepare``, ``meshae-prepare-sr``, ``meshae-train``, ``meshae-evaluate``, ``meshae-table``,
``meshae-remesh``.

Each is a thin Hydra wrapper (``@hydra.main`` on ``conf/config.yaml``) over one function of
:mod:`meshae.run.steps`, so every key can be overridden on the command line::

    meshae-train experiment=syn model=fc_ae train.seed=1 train.epochs=5
    meshae-train --cfg job            # print the composed config and exit

Expected failures (bad config, missing data, diverged training) end with exit code 1 and a
one-paragraph message instead of a traceback.

``meshae-remesh`` is a plain argparse command over :func:`meshae.run.remesh_folder.remesh_folder`
(a user's mesh file or folder → semi-regular meshes and reports)::

    meshae-remesh my_meshes/ -o my_meshes_sr --config default
"""

from __future__ import annotations

import logging
import sys
from typing import Callable

__all__ = ["prepare", "prepare_sr", "train", "evaluate", "table", "remesh"]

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


def remesh(argv: list[str] | None = None) -> None:
    """``meshae-remesh INPUT [-o OUT] [--config NAME]``: semi-regular remeshing of a file or folder."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="meshae-remesh",
        description="Remesh a mesh file or a folder of meshes (OBJ/PLY/OFF/STL) to semi-regular meshes: per input "
                    "an SR mesh as OBJ, PLY and npz (hierarchy + parametrization) and a report (JSON + markdown). "
                    "Files of one folder with the same connectivity are a sequence: remeshed once, transferred to "
                    "every frame.",
    )
    parser.add_argument("input", help="a mesh file or a folder of mesh files")
    parser.add_argument("-o", "--out", default=None, help="output folder (default: ./<input name>_sr)")
    parser.add_argument("--config", default="default", help="conf/remesh/<NAME>.yaml (default: default)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a setting, e.g. --set remesh.coarsen.target_faces=40 (repeatable)")
    parser.add_argument("--template-frame", type=int, default=0, help="frame of a sequence that is remeshed (default 0)")
    parser.add_argument("--frame-stride", type=int, default=1, help="evaluate every k-th frame of a sequence")
    parser.add_argument("--no-cache", action="store_true", help="do not reuse cached remeshings")
    parser.add_argument("-q", "--quiet", action="store_true", help="warnings and the summary only")
    args = parser.parse_args(argv)

    from pathlib import Path

    from meshae.errors import MeshDataError
    from meshae.run.config import ConfigError
    from meshae.run.remesh_folder import remesh_folder

    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    source = Path(args.input)
    out = Path(args.out) if args.out else Path.cwd() / f"{source.stem or source.name}_sr"
    try:
        reports = remesh_folder(source, out, args.config, overrides=args.overrides, use_cache=not args.no_cache,
                                template_frame=args.template_frame, frame_stride=args.frame_stride)
    except (ConfigError, MeshDataError, FileNotFoundError) as error:
        log.error("meshae-remesh failed: %s", error)
        sys.exit(1)
    for item in reports:
        if item.status == "ok":
            errors = item.report["errors"]
            print(f"{item.name}: {item.report['sr']['base_faces']} base faces, RecErr {errors['ours']['recerr_mean']:.4g} "
                  f"(without fitting {errors['unfitted']['recerr_mean']:.4g}), {len(item.report['warnings'])} warnings "
                  f"-> {item.out_dir}")
        else:
            print(f"{item.name}: FAILED: {item.error}")
    print(f"summary: {out / 'summary.md'}")
    if any(item.status != "ok" for item in reports):
        sys.exit(1)
