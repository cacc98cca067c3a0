#!/usr/bin/env bash
# The package as a user installs it: build the wheel, install it in a fresh virtualenv and
# run the CLI from another folder (version, shell completion, a 10 s scenario, packaged files).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$PYTHON" -m pip wheel --no-deps --quiet --wheel-dir "$work/dist" .
"$PYTHON" -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet "$work"/dist/platoonlab-*.whl
cd "$work"
bin="$work/venv/bin"
"$bin/platoonlab" --version
# The completion script (asked for by name: --show-completion detects the parent shell).
completion=$(_PLATOONLAB_COMPLETE=source_bash "$bin/platoonlab")
grep -q _PLATOONLAB_COMPLETE <<<"$completion"
"$bin/platoonlab" run paper-short --controller proposed --out "$work/out"
test -s "$work/out/report.html" && test -s "$work/out/timeseries.parquet"
"$bin/python" - <<'PY'
from importlib import metadata, resources

assert resources.files("platoonlab").joinpath("py.typed").is_file(), "py.typed missing from the wheel"
meta = metadata.metadata("platoonlab")
assert meta["License-Expression"] == "MIT", meta["License-Expression"]
files = [str(f) for f in metadata.files("platoonlab")]
assert any(f.endswith("licenses/LICENSE") for f in files), "LICENSE missing from the wheel"
print("wheel ok:", meta["Name"], meta["Version"])
PY
