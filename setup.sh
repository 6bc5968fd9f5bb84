#!/usr/bin/env bash
# One-command setup for openin-bench on Debian 12/13 (root, CPU only). Idempotent: every
# step checks first, and a second run with nothing to do takes a few seconds.
#   - Vulkan loader + Mesa lavapipe >= 24 (SAPIEN rejects Debian 12's Mesa 22), Chromium for
#     the report test
#   - .venv with torch==2.13.0 (CPU build) and the package with its extras (ray, dev, maniskill)
set -euo pipefail
cd "$(dirname "$0")"

log() { printf '[setup] %s\n' "$*"; }

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

mesa_major() {
  dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | sed -E 's/^([0-9]+:)?([0-9]+).*/\2/'
}

# The URI of the machine's own Debian archive entry (deb822 `URIs:` or a one-line `deb URI
# bookworm ...`), so the backports line uses the same mirror the machine already trusts.
debian_mirror() {
  { grep -hs -A3 '^Types: deb' /etc/apt/sources.list.d/*.sources |
      awk '/^URIs:/ {print $2}'
    [ -f /etc/apt/sources.list ] && awk '$1 == "deb" && $3 == "bookworm" {print $2}' /etc/apt/sources.list
  } | grep -v -- '-security' | grep '/debian/\?$' | head -n1 || true
}

install_system_packages() {
  local need=()
  local major; major=$(mesa_major || true)
  if [ -z "$major" ] || [ "$major" -lt 24 ] || ! dpkg -s libvulkan1 >/dev/null 2>&1; then
    need+=(mesa)
  fi
  command -v chromium >/dev/null 2>&1 || need+=(chromium)
  [ ${#need[@]} -eq 0 ] && { log "system packages present (mesa $major)"; return; }

  local debian_major; debian_major=$(cut -d. -f1 /etc/debian_version)
  local mesa_target=()
  if [ "$debian_major" = 12 ] || grep -q bookworm /etc/debian_version; then
    if ! grep -rqs bookworm-backports /etc/apt/sources.list /etc/apt/sources.list.d/; then
      local mirror; mirror=$(debian_mirror)
      [ -n "$mirror" ] || { echo "setup.sh: no Debian entry in /etc/apt/sources* to take the bookworm-backports mirror from" >&2; exit 2; }
      log "adding bookworm-backports from $mirror"
      echo "deb $mirror bookworm-backports main" |
        as_root tee /etc/apt/sources.list.d/bookworm-backports.list >/dev/null
    fi
    mesa_target=(-t bookworm-backports)
  fi
  log "apt-get install (${need[*]})"
  as_root apt-get update -qq
  export DEBIAN_FRONTEND=noninteractive
  as_root apt-get install -y -qq "${mesa_target[@]}" mesa-vulkan-drivers libvulkan1 >/dev/null
  as_root apt-get install -y -qq chromium >/dev/null
  log "mesa $(mesa_major)"
}

install_python_env() {
  local stamp=.venv/.openin-setup-stamp
  local want; want=$(cat pyproject.toml setup.sh | sha256sum | cut -c1-16)
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    log "python environment up to date"; return
  fi
  [ -x .venv/bin/python ] || python3 -m venv .venv
  .venv/bin/python -m pip install -q --upgrade pip
  # The CPU wheel on this machine's disk; an unpinned torch would pull a CUDA build of GBs.
  .venv/bin/python -m pip install -q torch==2.13.0
  .venv/bin/python -m pip install -q -e '.[ray,dev,maniskill]'
  echo "$want" > "$stamp"
  log "python environment installed"
}

warm_compiled_kernels() {
  # numba's cache of a fresh checkout is empty: compile the kernels once, with the types a suite
  # run gives them (one smoke episode each of vlfm and ofm-0.55), before tests start many
  # processes that would each compile them at once. numba recompiles a kernel whose source changed.
  if ls openin_bench/nav/__pycache__/*.nbi >/dev/null 2>&1; then
    log "compiled kernels cached"; return
  fi
  local warm; warm=$(mktemp -d)
  HF_HUB_OFFLINE=1 .venv/bin/openin-bench run suite smoke-v0 --agents vlfm,ofm-0.55 --limit 1 --workers 1 \
    --out "$warm/run" >/dev/null
  rm -rf "$warm"
  log "compiled kernels cached"
}

install_system_packages
install_python_env
warm_compiled_kernels
