#!/usr/bin/env bash
# Installs whatever of suspftc's build and run dependencies is missing, from Debian 12's
# own registry. Idempotent: packages already present are not touched, so running it twice
# costs one dpkg query. Needs root (or sudo) only when something is missing.
set -euo pipefail

# Everything the project builds against or runs, by Debian package name.
PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev            # linear algebra for the plant, controllers, observers
  libsundials-dev          # CVODE (BDF/Newton), the plant integrator
  cyclonedds-dev cyclonedds-tools   # DDS C API, idlc, ddsperf
  libddsc0debian           # Cyclone's DDS Security plugins (auth, access control, crypto)
  openssl libssl-dev       # scripts/make-pki.sh; the dds module checks the security files
  libyaml-cpp-dev          # scenario files
  libcli11-dev             # command-line parsing
  libspdlog-dev libfmt-dev # logging
  libgtest-dev libgmock-dev libbenchmark-dev   # tests and benchmarks
  tmux                     # the dashboard test drives susp dash in a real terminal
  iproute2                 # ip netns: the simulated hosts of scripts/multi-host-demo.sh
  python3-matplotlib python3-numpy   # the paper report: figures and tables (system Python)
  python3-scipy                      # the scipy peer of the closed loop (scripts/peer/)
  clang-14 libclang-rt-14-dev        # libFuzzer targets (scripts/fuzz.sh)
  clang-format-14                    # the clang_format test (scripts/check-format.sh)
  parallel                           # GNU parallel: campaign shards side by side (test_campaign_cli)
  slurm-wlm munge                    # a one-node Slurm cluster: the campaign job array test (scripts/slurm-local.sh)
  rt-tests                           # cyclictest: the timer-loop peer of the realtime figures (README)
  libmatio-dev                       # MATLAB recordings (MAT v7.3 over HDF5): the io module
  python3-h5py                       # the independent reader of those files in the tests
  python3-pandas                     # the CSV recordings as users load them (tests: pandas.read_csv)
  octave                             # MAT 5 recordings loaded by Octave in the tests (octave-cli; ~50 packages, ~1 min)
  libcivetweb-dev                    # susp web: the HTTP server and Server-Sent Events (client only)
  chromium                           # the web dashboard's browser test and its screenshot (headless)
  fonts-dejavu-core                  # a font for headless chromium to render the page's text with
  mkdocs                             # the manual in docs/ as a site, built strictly by the docs_site test
  pybind11-dev python3-dev           # the Python API (python/): the module's bindings and Python's headers
  python3-pytest                     # the Python API's tests (python_api: pytest on python/tests/)
  libfastrtps-dev fastddsgen         # Fast DDS (eProsima) and its IDL compiler: another vendor's client of suspd (tests/interop)
  help2man                           # man pages made from the programs' --help (cmake --install, the .deb)
  man-db                             # man -l of those pages in the install test
  dpkg-dev                           # dpkg-shlibdeps: the .deb's dependencies (cpack -G DEB)
  systemd                            # systemd-analyze: verify and security of the units in the install test
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
