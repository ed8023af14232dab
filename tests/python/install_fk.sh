#!/usr/bin/env bash
# Installs pyfk (tests/python/requirements-fk.txt) and what it needs into target/pydeps-fk
# of the repository (gitignored), for tests/python/loh1_fk.py:
#
#     bash tests/python/install_fk.sh
#     PYTHONPATH=target/pydeps-fk python3 tests/python/loh1_fk.py selftest
#
# Idempotent: does nothing when pyfk already imports from there (FORCE=1 reinstalls).
# pyfk 0.2.0 is an sdist whose setup.py imports numpy, Cython and cysignals and cimports
# scipy.special.cython_special, so its build dependencies go into the target first and
# pyfk is built with --no-build-isolation against them (PYTHONPATH = the target).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
target="$root/target/pydeps-fk"
python="${PYTHON:-python3}"
check() { PYTHONPATH="$target" "$python" -c 'import pyfk, obspy, scipy, numpy, matplotlib; print("pyfk", pyfk.__version__, "numpy", numpy.__version__, "scipy", scipy.__version__, "obspy", obspy.__version__)' 2>/dev/null; }
if [[ "${FORCE:-0}" != 1 ]] && check >/dev/null; then
    echo "install_fk.sh: already installed in $target: $(check)"
    exit 0
fi
echo "install_fk.sh: installing into $target with $("$python" --version 2>&1)"
rm -rf "$target"
mkdir -p "$target"
echo "+ pip install --target $target numpy scipy obspy 'cython<3' cysignals wheel"
"$python" -m pip install --disable-pip-version-check --no-warn-script-location -q \
    --target "$target" "numpy>=1.26" "scipy>=1.11" "obspy>=1.4" "cython>=0.29.32,<3" cysignals wheel
echo "+ PYTHONPATH=$target pip install --no-build-isolation --no-deps --target $target pyfk==0.2.0"
PYTHONPATH="$target" PATH="$target/bin:$PATH" "$python" -m pip install \
    --disable-pip-version-check --no-warn-script-location -q --no-cache-dir \
    --no-build-isolation --no-deps --target "$target" pyfk==0.2.0
echo "install_fk.sh: $(check)"
