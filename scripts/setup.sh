#!/usr/bin/env bash
# Creates .venv at the repository root and installs everything meshae needs (CPU torch first,
# then the pinned requirements, hexagdly without its deps, then meshae itself, editable).
# Idempotent: a second call with unchanged requirements only checks a stamp file.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
stamp=.venv/.meshae-installed
want=$(cat requirements.txt pyproject.toml scripts/setup.sh | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q torch==2.13.0
.venv/bin/python -m pip install -q -r requirements.txt
# hexagdly's declared dependency pulls a torchvision that breaks beside this torch.
.venv/bin/python -m pip install -q --no-deps hexagdly==2.0.2
.venv/bin/python -m pip install -q --no-deps -e .
echo "$want" > "$stamp"
