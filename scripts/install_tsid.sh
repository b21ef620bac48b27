#!/usr/bin/env bash
# Build TSID (the peer baseline of the comparison harness) from its PyPI sources against the
# installed pin. PyPI has only source packages of libtsid/tsid; a prebuilt wheel found in some
# caches is built against another libpinocchio and crashes (docs/design.md, speed). About 5.5
# minutes on 2 cores. Usage: bash scripts/install_tsid.sh   (in the environment qpforce uses)
set -euo pipefail
PIN_VERSION="$(python -c 'import pinocchio; print(pinocchio.__version__)')"
echo "building TSID 1.10.0 against pin ${PIN_VERSION}"
python -m pip install "pin==${PIN_VERSION}" "cmeel[build]" eiquadprog jrl-cmakemodules cmeel-eigen \
    "libpinocchio[build]==${PIN_VERSION}" "eiquadprog[build]" "pin[build]==${PIN_VERSION}"
export CMEEL_RUN_TESTS=false
python -m pip install --no-cache-dir --no-build-isolation --no-deps --no-binary libtsid libtsid==1.10.0
python -m pip install --no-cache-dir --no-build-isolation --no-deps --no-binary tsid tsid==1.10.0
python -c "import tsid, pinocchio; print('tsid', tsid.__version__ if hasattr(tsid, '__version__') else 'ok')"
