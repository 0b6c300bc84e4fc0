#!/usr/bin/env bash
# One-time (and idempotent) set-up of a fresh Debian machine for rfppo, run as root or with
# sudo: system packages, a virtual environment in .venv, torch (CPU, pinned), the build tools
# and rfppo itself built with its C++ tests. Re-running only does what is missing, then
# rebuilds rfppo incrementally.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(
  g++ make pkg-config
  libeigen3-dev libgdal-dev libompl-dev libgtest-dev nlohmann-json3-dev
  libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
)
TORCH_VERSION=2.13.0  # this pin takes the CPU wheel; an unpinned torch may pull a CUDA build
PYTHON=${PYTHON:-python3}

log() { printf '[setup] %s\n' "$*"; }

# ---- system packages (Debian)
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
# A Python with venv and headers: the system one needs python3-venv and python3-dev.
if ! "$PYTHON" -c "import venv, ensurepip, sysconfig, os; assert os.path.exists(os.path.join(sysconfig.get_paths()['include'], 'Python.h'))" 2>/dev/null; then
  missing+=(python3 python3-venv python3-dev)
fi
if ((${#missing[@]})); then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  log "installing Debian packages: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

"$PYTHON" -c "import sys; sys.exit(sys.version_info < (3, 11))" || {
  echo "[setup] rfppo needs Python >= 3.11, $PYTHON is $("$PYTHON" --version)" >&2; exit 1; }

# ---- virtual environment (made again when an existing one comes from another interpreter)
base_of() { "$1" -c "import sys; print(sys.base_prefix, sys.version_info[:2])" 2>/dev/null; }
if [ -x .venv/bin/python ] && [ "$(base_of .venv/bin/python)" != "$(base_of "$PYTHON")" ]; then
  log "the existing .venv was made from another Python than $PYTHON; making it again"
  rm -rf .venv
fi
if [ ! -x .venv/bin/python ]; then
  log "creating .venv"
  "$PYTHON" -m venv .venv
fi
VPY=.venv/bin/python
PIP=("$VPY" -m pip --disable-pip-version-check -q)

if ! "$VPY" -c "import torch, sys; sys.exit(torch.__version__.split('+')[0] != '$TORCH_VERSION')" 2>/dev/null; then
  # The CPU wheel: from a local wheel folder when one holds it (RFPPO_WHEEL_DIR, pip's own
  # PIP_FIND_LINKS, or /opt/wheels), else from PyTorch's CPU index (PyPI's Linux wheel of the
  # same version is the multi-GB CUDA build).
  torch_source=(--index-url https://download.pytorch.org/whl/cpu --extra-index-url https://pypi.org/simple)
  for dir in ${RFPPO_WHEEL_DIR:-} ${PIP_FIND_LINKS:-} /opt/wheels; do
    if compgen -G "$dir/torch-$TORCH_VERSION+cpu-*.whl" >/dev/null; then
      torch_source=(--find-links "$dir")
      break
    fi
  done
  log "installing torch==$TORCH_VERSION (CPU) with ${torch_source[*]}"
  "${PIP[@]}" install "${torch_source[@]}" "torch==$TORCH_VERSION"
fi
"${PIP[@]}" install "scikit-build-core>=0.10" "pybind11>=2.12" "cmake>=3.20" ninja

# ---- rfppo itself, with its test extras (RFPPO_EXTRAS, default test; tools/test.sh adds ray);
# the C++ unit tests are built in the same tree
EXTRAS=${RFPPO_EXTRAS:-test}
log "building and installing rfppo[$EXTRAS]"
# --config-settings, not its short form -C: Debian 12's pip 23.0 knows only the long one.
"${PIP[@]}" install --no-build-isolation \
  --config-settings=build-dir=build/py --config-settings=cmake.define.BUILD_TESTING=ON ".[$EXTRAS]"
log "done: activate with 'source .venv/bin/activate'"
