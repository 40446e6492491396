#!/usr/bin/env bash
# tools/setup.sh: install every Debian 12 (bookworm) package ScrollGrid needs to build, test and run.
#
#   tools/setup.sh            # as root: installs what is missing; as a user: checks only
#
# Idempotent. It asks dpkg-query which packages are missing; when none is, it exits 0 at once and needs no
# root. When some are missing it needs root: it then runs `apt-get update` and installs only the missing
# ones without recommends. As a non-root user it fails naming the missing packages and the command to run.
#
# Environment:
#   SCROLLGRID_EXTRA_PACKAGES  more package names, space-separated, treated like the list below
#   SCROLLGRID_SETUP_QUIET=1   print nothing when everything is already installed
set -euo pipefail

# The one list of packages, by what uses them.
packages=(
  # Toolchain and build: g++ 12, make, CMake, git for the clone, pkg-config for find modules.
  build-essential cmake git pkg-config
  # Algorithmic core (common/): Eigen is its only dependency.
  libeigen3-dev
  # Tests and benchmarks (tests/): GoogleTest, GoogleMock, Google Benchmark.
  libgtest-dev libgmock-dev libbenchmark-dev
  # Logging at process boundaries (services/, tools/): spdlog on fmt.
  libspdlog-dev libfmt-dev
  # Stereo matching (StereoSGBM) and image handling for the stereo service and the simulated camera.
  libopencv-dev
  # The simulator's tree models (COLLADA meshes of forest_gen, common/sim/data): assimp reads them.
  # Its Gazebo SDF world files (common/sim world_file): tinyxml2 reads and writes them.
  libassimp-dev libtinyxml2-dev
  # Embree casts the camera's rays on those meshes (single-precision BVH, common/sim mesh_scene).
  libembree-dev
  # Its OctoMap worlds (.bt octrees, common/sim octomap_world): liboctomap reads them.
  liboctomap-dev
  # Message schema (proto/) and its C++ code generator.
  libprotobuf-dev protobuf-compiler
  # Service and deployment configuration (deploy/*.yaml) and command lines of the tools and services.
  libyaml-cpp-dev libcli11-dev
  # Trajectory optimisation of the planner (B-spline, NLopt C++ API).
  libnlopt-cxx-dev
  # Experiment tables and plots (tools/ scripts writing docs/results/).
  python3 python3-matplotlib
  # Transport between processes: Cyclone DDS C API, idlc and ddsperf; the iceoryx C binding it uses for
  # shared memory (a dependency of cyclonedds-dev, listed so it is checked), and iceoryx for iox-roudi.
  cyclonedds-dev cyclonedds-tools libiceoryx-binding-c-dev iceoryx
  # Process supervision of the pipeline (deploy/supervisord.conf).
  supervisor
  # Fuzzing of the decoders (tools/fuzz.sh, tests/fuzz): clang with its libFuzzer runtime.
  clang libclang-rt-14-dev
  # Two-host tests in network namespaces (tools/two_hosts.sh): ip from iproute2.
  iproute2
)
if [[ -n ${SCROLLGRID_EXTRA_PACKAGES:-} ]]; then
  read -r -a extra <<<"$SCROLLGRID_EXTRA_PACKAGES"
  packages+=("${extra[@]}")
fi

# The packages of the arguments that dpkg does not report "install ok installed" (one dpkg-query call).
missing_of() {
  local -A ok=()
  local name rest
  while read -r name rest; do
    [[ $rest == "install ok installed" ]] && ok[$name]=1
  done < <(dpkg-query -W -f='${Package} ${Status}\n' "$@" 2>/dev/null || true)
  for name in "$@"; do
    [[ -n ${ok[$name]:-} ]] || echo "$name"
  done
}

mapfile -t missing < <(missing_of "${packages[@]}")

if [[ ${#missing[@]} -eq 0 ]]; then
  [[ ${SCROLLGRID_SETUP_QUIET:-0} == 1 ]] || echo "setup.sh: all ${#packages[@]} packages are installed"
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  {
    echo "setup.sh: ${#missing[@]} package(s) missing: ${missing[*]}"
    echo "Install them as root, either with"
    echo "  sudo $0"
    echo "or directly with"
    echo "  sudo apt-get update && sudo apt-get install -y --no-install-recommends ${missing[*]}"
  } >&2
  exit 1
fi

echo "setup.sh: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends "${missing[@]}" ||
  { echo "setup.sh: apt-get install failed for: ${missing[*]}" >&2; exit 1; }

# Confirm: apt-get can succeed while a package stays unconfigured.
mapfile -t still < <(missing_of "${missing[@]}")
if [[ ${#still[@]} -gt 0 ]]; then
  echo "setup.sh: still not installed after apt-get: ${still[*]}" >&2
  exit 1
fi
echo "setup.sh: done"
