#!/bin/sh
# CTest's python.pytest: pytest on python/tests with the build tree's module.
#   run_pytest.sh PYTHON MODULE_DIR TESTS_DIR PLCR_BINARY
# (the executable: the tests compare Model.lift with plcr lift).
# Exit 77 (skipped) when PYTHON has no numpy or pytest (Debian: python3-numpy python3-pytest).
set -eu
python=$1 module_dir=$2 tests=$3
export PLCR_BINARY=$4
unset PLCR_MODEL PLCR_MODEL_DIR  # the module finds the bundled models itself
if ! "$python" -c 'import numpy, pytest' 2>/dev/null; then
  echo "python.pytest: skipped: $python has no numpy or pytest (Debian: apt-get install python3-numpy python3-pytest)"
  exit 77
fi
cd "$tests"
export PYTHONDONTWRITEBYTECODE=1  # no __pycache__ in the source tree
PYTHONPATH="$module_dir${PYTHONPATH:+:$PYTHONPATH}" exec "$python" -m pytest -q -p no:cacheprovider "$tests"
