#!/usr/bin/env bash
# The test command: installs what the tests need (Debian's chromium, and libblas3 and liblapack3
# for OpenSeesPy's wheel; the package with its test extras in a virtual environment) and runs
# the whole suite. Used by .ci/run.
# Extra arguments go to pytest: `bash tests/run.sh -m "not slow"` is the quick tier.
set -euo pipefail
cd "$(dirname "$0")/.."

MISSING=()
command -v chromium >/dev/null 2>&1 || MISSING+=(chromium)
ldconfig -p | grep 'libblas\.so\.3 ' >/dev/null || MISSING+=(libblas3)
ldconfig -p | grep 'liblapack\.so\.3 ' >/dev/null || MISSING+=(liblapack3)
if [ "${#MISSING[@]}" -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${MISSING[@]}" >/dev/null
fi

VENV="${INCHWORM_TEST_VENV:-.venv-test}"
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
# The install is editable, so only a change of the dependencies (pyproject.toml) or of the
# interpreter calls for a new one; the stamp records what the last install was made from.
STAMP="$VENV/.inchworm-installed"
WANTED="$(cat pyproject.toml tests/plugin_pack/pyproject.toml | sha256sum | cut -d' ' -f1) $("$VENV/bin/python" -VV | tr -d '\n') $(pwd)"
if [ "$(cat "$STAMP" 2>/dev/null)" != "$WANTED" ]; then
  "$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null
  "$VENV/bin/python" -m pip install -q -e ".[test]"
  echo "$WANTED" > "$STAMP"
fi
# One pytest worker per core (pytest-xdist): CI's two cores halve the suite's time. Tests are dealt out one
# by one; those marked xdist_group (the tutorial, whose commands build on each other's files) stay on one
# worker, in order. `-n 0` runs the suite in one process.
exec "$VENV/bin/python" -m pytest -q -n auto --dist loadgroup "$@"
