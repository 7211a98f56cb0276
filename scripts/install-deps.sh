#!/usr/bin/env bash
# Installs the Debian 12 packages tasc needs, only those missing (idempotent). Nothing is
# downloaded from anywhere but Debian's archive. Run as root (or with sudo available).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build git ccache pkg-config
  libeigen3-dev          # linear algebra, rotations, everything geometric
  libceres-dev           # bounded full-pose IK, robust alignment solve
  libcli11-dev           # command-line parsing, subcommand dispatch
  nlohmann-json3-dev     # JSON formats (scene.json, graph.json, tool outputs)
  libspdlog-dev          # logging to stderr
  libopencv-dev          # image processing (Canny, watershed, morphology), overlay drawing; imgcodecs in tests only
  libpng-dev             # PNG reading and writing (lib/tasc/scene/image_codec.cpp)
  libjpeg62-turbo-dev    # JPEG decoding of ROS CompressedImage messages (image_codec.cpp)
  libcgal-dev            # AABB-tree ray casting for the synthetic renderer, oriented boxes
  libpcl-dev             # point-cloud processing: RANSAC plane, clustering, PLY
  libcpp-httplib-dev     # HTTP client for live OpenAI-compatible VLM servers (and the test server)
  libgtest-dev libgmock-dev  # unit and end-to-end tests
  libbenchmark-dev       # micro-benchmarks under bench/
  gnuplot-nox            # plots (optional at run time)
  graphviz               # graph.dot -> PNG (optional at run time)
  libboost-math-dev      # t and normal distributions for score's statistics (header-only)
  libboost-dev           # Boost.Geometry (header-only): convex-hull footprints of the synthetic clutter layout
  libyaml-cpp-dev        # configs/regression.yaml (the regression gate's tolerances)
  libnlopt-dev           # derivative-free bounded optimiser (Subplex) for `tasc calibrate-user`
  libssl-dev             # SHA-256 of user profiles recorded in run.json (also pulled in by cpp-httplib)
  clang-format           # the CI formatting check (scripts/check-format.sh, .clang-format)
  clang libclang-rt-14-dev  # libFuzzer targets under fuzz/ (scripts/fuzz.sh, the CI fuzz smoke run)
  slurm-wlm munge        # the single-node Slurm cluster of scripts/slurm/test-local-cluster.sh (docs/cluster.md)
  python3 python3-yaml   # scripts/slurm/sweep.py: expands a YAML grid of profiles x limit sets x methods into arrays
  libsqlite3-dev         # ROS 2 bags: the rosbag2 sqlite3 storage (.db3, Foxy to Humble)
  libzstd-dev liblz4-dev # ROS 2 bags: zstd / lz4 compressed MCAP chunks
  zlib1g-dev             # ROS 2 bags: CRC-32 of MCAP chunks
)
# Benchmark-only (not a tasc dependency): bench/open3d_plane_dbscan.py, the Open3D 0.16 plane
# RANSAC + DBSCAN pipeline that docs/perception.md compares tasc's grounding with (time and
# objects separated); OpenCV's and NumPy's Python bindings read the frames.
PACKAGES+=(python3-open3d python3-opencv python3-numpy)
# Test-time only: node + npm run the independent MCAP/CDR bag writer of tests/bag (tests/package.json).
# Debian's packages unless a node is already installed (another node's npm would conflict).
command -v node >/dev/null 2>&1 || PACKAGES+=(nodejs)
command -v npm >/dev/null 2>&1 || PACKAGES+=(npm)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: missing packages (${missing[*]}); run as root or install sudo" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
