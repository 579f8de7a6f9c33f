#!/usr/bin/env bash
# Builds benches/pinocchio/aba_bench.cpp into target/pinocchio/aba_bench against the `pin` wheel
# (Pinocchio's headers and libraries in its site-packages/cmeel.prefix). Quiet on success; skips
# the compile when the binary is newer than this script and the source and was built against
# the same prefix (target/pinocchio/aba_bench.prefix). Run it again at will.
#
#   benches/pinocchio/build.sh        # PYTHON (default: .venv/bin/python, else python3) must
#                                     # import pinocchio
#   target/pinocchio/aba_bench "$robots/panda_description/urdf/panda.urdf" panda_hand [--dump F]
#   benches/pinocchio/build.sh --run  # builds, then times the Panda (tip panda_hand) and the
#                                     # xArm7 (tip link7) of example-robot-data
#
# Needs: g++ (C++17), the `pin` wheel, and two sets of headers that wheel does not ship:
# - Eigen: the cmeel prefix's include/eigen3 (the cmeel-eigen wheel) if there, else Debian's
#   libeigen3-dev (3.4.0, the version the wheel's Eigen-based ABI expects);
# - urdfdom_headers (urdf_model/*.h, included by pinocchio/parsers/urdf.hpp): the cmeel prefix's
#   (the cmeel-urdfdom-headers wheel) if there, else Debian's liburdfdom-headers-dev. Pinocchio's
#   URDF parsing is compiled into libpinocchio_parsers.so; this file only sees the urdf types'
#   declarations, so Debian's older 1.0.5 headers serve as well as the 3.0.0 the wheel was built with.
#   apt-get install -y --no-install-recommends libeigen3-dev liburdfdom-headers-dev
# The wheel's libraries are found at run time through an rpath to the cmeel lib directory: no
# LD_LIBRARY_PATH.
#
# Flags: -O3 -DNDEBUG, and deliberately no -march=native:
# - the Rust side it is compared with is built for baseline x86-64 (SSE2), so both get the same
#   instruction set;
# - Eigen's alignment (EIGEN_MAX_ALIGN_BYTES) follows the instruction set, and the wheel's
#   libraries, built for baseline x86-64, share pinocchio::Model / Data objects with this code:
#   AVX here would give those types another layout than in the wheel.
set -euo pipefail

run=false
case "${1:-}" in
  "") ;;
  --run) run=true ;;
  *) echo "usage: benches/pinocchio/build.sh [--run]" >&2; exit 2 ;;
esac

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source="$root/benches/pinocchio/aba_bench.cpp"
out="$root/target/pinocchio/aba_bench"

fail() { echo "benches/pinocchio/build.sh: $*" >&2; exit 1; }

python="${PYTHON:-}"
if [ -z "$python" ]; then
  if [ -x "$root/.venv/bin/python" ]; then python="$root/.venv/bin/python"; else python=python3; fi
fi
command -v "$python" >/dev/null || fail "no Python '$python' (set PYTHON to a Python with the pin wheel)"
command -v g++ >/dev/null || fail "no g++ (apt-get install -y --no-install-recommends g++)"

# site-packages/cmeel.prefix: pinocchio is in <prefix>/lib/pythonX.Y/site-packages/pinocchio.
prefix="$("$python" -c '
import pathlib, pinocchio
print(next(p for p in pathlib.Path(pinocchio.__file__).resolve().parents if p.name == "cmeel.prefix"))
' 2>/dev/null)" || fail "$python cannot import pinocchio from a cmeel prefix (pip install pin)"
include="$prefix/include"
lib="$prefix/lib"
[ -f "$include/pinocchio/algorithm/aba.hpp" ] || fail "no Pinocchio headers in $include"
[ -f "$include/pinocchio/parsers/urdf.hpp" ] || fail "no Pinocchio URDF parser headers in $include"
for library in pinocchio_default pinocchio_parsers urdfdom_model; do
  [ -e "$lib/lib$library.so" ] || fail "no lib$library.so in $lib"
done

if [ -f "$include/eigen3/Eigen/Core" ]; then
  eigen="$include/eigen3"
elif [ -f /usr/include/eigen3/Eigen/Core ]; then
  eigen=/usr/include/eigen3
else
  fail "no Eigen headers (neither $include/eigen3 nor /usr/include/eigen3): apt-get install -y --no-install-recommends libeigen3-dev"
fi

if [ ! -f "$include/urdf_model/model.h" ] && [ ! -f /usr/include/urdf_model/model.h ]; then
  fail "no urdfdom headers (urdf_model/model.h, neither in $include nor /usr/include): apt-get install -y --no-install-recommends liburdfdom-headers-dev"
fi

# Up to date: newer than the source and this script, and built against the same prefix.
stamp="$out.prefix"
if ! { [ -x "$out" ] && [ "$out" -nt "$source" ] && [ "$out" -nt "${BASH_SOURCE[0]}" ] &&
  [ "$(cat "$stamp" 2>/dev/null)" = "$prefix $eigen" ]; }; then
  build=true
else
  build=false
fi
mkdir -p "$(dirname "$out")"

# The compile definitions the wheel's CMake targets export (pinocchio_headers, pinocchio_default,
# pinocchio_parsers in lib/cmake/pinocchio/pinocchioTargets.cmake); they must match the wheel's
# build, since its libraries and this file share Pinocchio's types. With
# PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION the headers declare the wheel's explicit
# instantiations extern (aba_bench --wheel calls those).
defines=(
  -DBOOST_MPL_LIMIT_LIST_SIZE=30
  -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  -DPINOCCHIO_WITH_COLLISION
  -DPINOCCHIO_WITH_URDFDOM
  -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0
  -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
  -DCOAL_BACKWARD_COMPATIBILITY_WITH_HPP_FCL
  -DCOAL_HAS_OCTOMAP
  -DCOAL_HAVE_OCTOMAP
  -DOCTOMAP_MAJOR_VERSION=1
  -DOCTOMAP_MINOR_VERSION=10
  -DOCTOMAP_PATCH_VERSION=0
)

# Compile to a temporary name: a failed or interrupted build leaves no binary that looks current.
if $build; then
  log="$(mktemp)"
  trap 'rm -f "$log" "$out.tmp"' EXIT
  if ! g++ -std=c++17 -O3 -DNDEBUG -w "${defines[@]}" \
    -isystem "$include" -isystem "$include/pinocchio/deprecated" -isystem "$eigen" \
    "$source" -o "$out.tmp" \
    -L"$lib" -Wl,-rpath,"$lib" \
    -lpinocchio_parsers -lpinocchio_collision -lpinocchio_default -lcoal \
    -lurdfdom_model -lurdfdom_world -lurdfdom_sensor -lconsole_bridge -ltinyxml2 \
    -lboost_filesystem -lboost_serialization \
    >"$log" 2>&1; then
    cat "$log" >&2
    fail "compiling $source failed"
  fi
  mv "$out.tmp" "$out"
  echo "$prefix $eigen" >"$stamp"
fi

if $run; then
  robots="$prefix/share/example-robot-data/robots"
  [ -d "$robots" ] || fail "no $robots (pip install example-robot-data)"
  "$out" "$robots/panda_description/urdf/panda.urdf" panda_hand --robot panda
  "$out" "$robots/xarm_description/urdf/xarm7.urdf" link7 --robot xarm7
fi
