#!/bin/sh
# CTest's python.installed: cmake --install into a temporary prefix, then the installed module
# (away from the build tree, no PLCR_MODEL* variables) finds the installed bundled models.
#   run_installed.sh CMAKE BUILD_DIR PYTHON PACKAGE_DIR (PLCR_PYTHON_INSTALL_DIR, under the prefix)
set -eu
cmake=$1 build=$2 python=$3 package_dir=$4
prefix=$(mktemp -d "${TMPDIR:-/tmp}/plcr-python-install.XXXXXX")
trap 'rm -rf "$prefix"' EXIT
"$cmake" --install "$build" --prefix "$prefix" >/dev/null
unset PLCR_MODEL PLCR_MODEL_DIR
test -f "$prefix/$package_dir/plcr/__init__.py"
cd "$prefix"
PYTHONPATH="$prefix/$package_dir" PYTHONDONTWRITEBYTECODE=1 "$python" -c '
import sys, plcr
prefix = sys.argv[1]
assert plcr.__file__ == prefix + "/" + sys.argv[2] + "/plcr/__init__.py", plcr.__file__
model = plcr.load_model("default")
assert model.path == prefix + "/share/plcr/models/default.plcr", model.path
assert plcr.load_model("wide-research").name == "wide-research"
' "$prefix" "$package_dir"
echo "the installed module in $prefix/$package_dir found $prefix/share/plcr/models"
