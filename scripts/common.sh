# Shell helpers shared by scripts/setup.sh and scripts/setup_robomme.sh (sourced, never run).
# The caller sets LOG_TAG (its log prefix) and VENV (the virtual environment pip installs into).

#: SAPIEN renders on the CPU through Mesa lavapipe, which needs VK_KHR_external_semaphore_fd (Mesa >= 24.3)
MIN_MESA=24.3

log() { printf '[%s] %s\n' "$LOG_TAG" "$*"; }
die() { log "$*"; exit 1; }

mesa_version() {  # the installed mesa-vulkan-drivers' upstream version, or nothing
  dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | sed -E 's/^[0-9]+://; s/[-+~].*//' || true
}

version_ge() {  # version_ge A B: A >= B
  [ -n "$1" ] && [ "$(printf '%s\n%s\n' "$2" "$1" | sort -V | head -n1)" = "$2" ]
}

mesa_ready() {  # Mesa lavapipe >= MIN_MESA and the Vulkan loader are installed
  version_ge "$(mesa_version)" "$MIN_MESA" && dpkg -s libvulkan1 >/dev/null 2>&1
}

pip_install() {  # quiet pip, without the warnings about local index folders some machines name
  "$VENV/bin/python" -m pip install -q "$@" 2>&1 | grep -v "is ignored: it is neither a file nor a directory" || true
  return "${PIPESTATUS[0]}"
}
