#!/usr/bin/env bash
# Set up simplearm-gym on a fresh Debian 12/13 machine (Python 3.11, no GPU).
# Idempotent: a second run changes nothing that is already in place.
#   1. system packages SAPIEN needs to render on the CPU (Mesa lavapipe >= 24.3)
#   2. a virtual environment in .venv with the package installed in editable mode
# Environment: VENV (default .venv), EXTRAS (default "dev"), PYTHON (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=${VENV:-.venv}
EXTRAS=${EXTRAS:-dev}
PYTHON=${PYTHON:-python3}

LOG_TAG=setup
# shellcheck source=scripts/common.sh
. scripts/common.sh

sudo_if_needed() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    log "need root to run: $*"; exit 1; fi
}

install_system_packages() {
  if ! command -v apt-get >/dev/null; then
    log "not a Debian system: install Mesa >= $MIN_MESA (lavapipe) and libvulkan1 yourself"; return
  fi
  if mesa_ready; then
    log "Mesa lavapipe $(mesa_version) already installed"; return
  fi
  local codename; codename=$(. /etc/os-release; echo "${VERSION_CODENAME:-}")
  local target=()
  if [ "$codename" = "bookworm" ]; then
    # Debian 12 ships Mesa 22.3, which lacks VK_KHR_external_semaphore_fd; backports has 25.x.
    if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
      log "adding bookworm-backports"
      echo "deb http://deb.debian.org/debian bookworm-backports main" |
        sudo_if_needed tee /etc/apt/sources.list.d/simplearm-backports.list >/dev/null
    fi
    target=(-t bookworm-backports)
  fi
  log "installing Mesa lavapipe and Vulkan loader"
  sudo_if_needed apt-get update -qq
  DEBIAN_FRONTEND=noninteractive sudo_if_needed apt-get install -y -qq "${target[@]}" \
    mesa-vulkan-drivers libvulkan1 libegl1 libgl1 >/dev/null
  local have; have=$(mesa_version)
  version_ge "$have" "$MIN_MESA" || die "Mesa $have < $MIN_MESA: SAPIEN cannot render"
  log "Mesa lavapipe $have installed"
}

install_python_packages() {
  if [ ! -x "$VENV/bin/python" ]; then
    log "creating virtual environment $VENV"
    "$PYTHON" -m venv "$VENV"
  fi
  local py="$VENV/bin/python"
  local stamp="$VENV/.simplearm-installed"
  local want; want=$(cat setup.cfg pyproject.toml | sha1sum | cut -d' ' -f1)-$EXTRAS
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    log "python packages up to date in $VENV"; return
  fi
  pip_install --upgrade pip wheel
  # The CPU build of torch lies on this machine's disk; an unpinned torch pulls CUDA (several GB).
  "$py" -m pip show torch >/dev/null 2>&1 || pip_install torch==2.13.0
  pip_install -e ".[$EXTRAS]"
  echo "$want" > "$stamp"
  log "installed simplearm-gym[$EXTRAS] into $VENV"
}

install_system_packages
install_python_packages
