# Shared by scripts/start and scripts/test: install what is missing from
# Debian's packages, then configure and build. Sourced, not run.
set -euo pipefail

GRAN_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
GRAN_BUILD="${GRAN_BUILD:-$GRAN_ROOT/build}"
GRAN_JOBS="${GRAN_JOBS:-$(nproc)}"

# Debian packages the build and the tests need (gnuplot-nox draws the figures
# of gransim reproduce; without it the scripts are written, not the PNGs;
# FreeType, fontconfig and DejaVu draw the snapshots' captions; libav* encode
# the movies of GET .../movie, which answers 501 without them; OpenMPI runs
# gransim sweep under mpirun, which builds without it on local threads).
GRAN_PACKAGES=(build-essential cmake pkg-config libeigen3-dev libsundials-dev
  libcpp-httplib-dev nlohmann-json3-dev libosmesa6-dev libpng-dev libjpeg62-turbo-dev libhwy-dev libgtest-dev
  libbenchmark-dev gnuplot-nox libfftw3-dev libfreetype-dev libfontconfig-dev
  fonts-dejavu-core libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
  libopenmpi-dev openmpi-bin)
# What only the tests need: the Python client's and the notebooks'.
GRAN_TEST_PACKAGES=(python3-requests python3-pandas python3-pytest python3-matplotlib
  python3-nbclient python3-ipykernel python3-nbformat python3-ase python3-pip python3-setuptools)

gran_log() { printf '\033[1m[granserve]\033[0m %s\n' "$*" >&2; }

gran_as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

# Installs the packages of $@ that dpkg does not know as installed.
gran_install_packages() {
  local missing=()
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
      missing+=("$pkg")
  done
  if [ "${#missing[@]}" -gt 0 ]; then
    gran_log "installing: ${missing[*]}"
    gran_as_root apt-get update -q
    gran_as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
  fi
}

# The browser frontend and its test: Node.js with npm (either may come from
# outside dpkg, so look for the commands first), Debian's chromium for the
# browser tests (gran_install_web browser), and the npm packages of
# web/package-lock.json (uPlot, playwright-core), installed with npm ci when
# web/node_modules is missing or older than the lock file.
gran_install_node() {
  command -v node >/dev/null 2>&1 || gran_install_packages nodejs
  command -v npm >/dev/null 2>&1 || gran_install_packages npm
}
gran_install_web() {
  gran_install_node
  if [ "${1:-}" = browser ]; then gran_install_packages chromium; fi
  local web="$GRAN_ROOT/web"
  if [ ! -f "$web/node_modules/.package-lock.json" ] ||
    [ "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]; then
    gran_log "installing the frontend's npm packages in $web"
    (cd "$web" && npm ci --no-audit --no-fund)
  fi
}

# gran_build [TARGET...]: configure and build the targets (default: all of
# them, tests and benchmarks included). scripts/start builds granserve only.
#
# For all targets, what only the tests need (the Python packages, chromium,
# the npm packages) is installed while the build runs: on a fresh machine
# those installs took ~2 minutes (apt's history: Python 78 s, chromium 30 s),
# most of it downloading and unpacking while a core was idle. The build needs
# only node (CMake registers the browser tests with it) and python3, which
# come first. gran_build waits for the installs and fails if they did, with
# their log.
gran_build() {
  gran_install_packages "${GRAN_PACKAGES[@]}"
  local installs="" installs_log=""
  if [ "$#" -eq 0 ]; then
    gran_install_node
    gran_install_packages python3
    installs_log="$(mktemp)"
    # A subshell of its own, so that set -e stops it at the first failure.
    (
      gran_install_packages "${GRAN_TEST_PACKAGES[@]}"
      gran_install_web browser
    ) >"$installs_log" 2>&1 &
    installs=$!
    gran_log "installing what the tests need in the background (pid $installs)"
  else
    gran_install_web
  fi
  gran_log "configuring in $GRAN_BUILD"
  # GRAN_WERROR=ON (CI) makes compiler warnings errors.
  cmake -S "$GRAN_ROOT" -B "$GRAN_BUILD" -DCMAKE_BUILD_TYPE=Release \
    -DGRAN_WERROR="${GRAN_WERROR:-OFF}" >/dev/null
  gran_log "building ${*:-every target} with $GRAN_JOBS jobs"
  if [ "$#" -eq 0 ]; then
    cmake --build "$GRAN_BUILD" -j "$GRAN_JOBS"
  else
    cmake --build "$GRAN_BUILD" -j "$GRAN_JOBS" --target "$@"
  fi
  if [ -n "$installs" ]; then
    local rc=0
    wait "$installs" || rc=$?
    cat "$installs_log" >&2
    rm -f "$installs_log"
    if [ "$rc" -ne 0 ]; then
      gran_log "installing what the tests need failed (exit $rc; its log is above)"
      return "$rc"
    fi
  fi
}
