#!/bin/sh
# Builds bench/pinocchio/bench.cpp against Pinocchio's C++ library from its pip wheels.
#
#   bench/pinocchio/build.sh            # into $CARGO_TARGET_DIR/pinocchio (default target/pinocchio)
#
# 1. A virtual environment under that directory with the pinned wheels: `libpinocchio` (the C++
#    library of the `pin` package, without the Python bindings) and the cmeel packages it
#    depends on (Boost, urdfdom, coal, …), plus `cmeel-eigen` and `cmeel-urdfdom-headers`, the
#    headers the wheels were built against, which pip installs only for building. urdfdom is
#    pinned to 4.0.1: libpinocchio_parsers 3.9.0 links liburdfdom_*.so.4.0, while pip would
#    pick 6.0.0 (and urdfdom 4.0.1 links libtinyxml2.so.10). Headers and libraries land in …/site-packages/cmeel.prefix/.
# 2. Two programs, both with g++ -O3 -march=x86-64 -DNDEBUG (the same baseline instruction set
#    as a default Rust build: SSE2, no AVX, no FMA):
#    - pinocchio_bench: Pinocchio's algorithms instantiated from its headers in this
#      translation unit, i.e. compiled with these flags (what Pinocchio's own benchmarks do);
#    - pinocchio_bench_lib: with PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, so RNEA, CRBA and ABA
#      are the wheel's precompiled ones in libpinocchio_default.so.
#    Both link libpinocchio_parsers (URDF) with an rpath to the environment.
#
# Settings: PYTHON (default python3), CXX (default g++), PIN_VERSION (default 3.9.0).
set -eu

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
out="${CARGO_TARGET_DIR:-$repo/target}/pinocchio"
python=${PYTHON:-python3}
cxx=${CXX:-g++}
version=${PIN_VERSION:-3.9.0}

mkdir -p "$out"
if [ ! -x "$out/venv/bin/pip" ]; then
    "$python" -m venv "$out/venv"
fi
"$out/venv/bin/pip" install --disable-pip-version-check --quiet \
    "libpinocchio==$version" "cmeel-urdfdom==4.0.1" "cmeel-urdfdom-headers==1.1.2" "cmeel-tinyxml2==10.0.0" "cmeel-eigen==3.4.1"

prefix=$(ls -d "$out"/venv/lib/python*/site-packages/cmeel.prefix | head -n 1)
[ -d "$prefix/include/pinocchio" ] || { echo "no Pinocchio headers under $prefix" >&2; exit 1; }

flags="-std=c++17 -O3 -march=x86-64 -DNDEBUG -DPINOCCHIO_WITH_URDFDOM \
    -I$prefix/include -I$prefix/include/eigen3 -I$prefix/include/urdfdom -I$prefix/include/urdfdom_headers"
libs="-L$prefix/lib -Wl,-rpath,$prefix/lib -lpinocchio_default -lpinocchio_parsers \
    -lurdfdom_model -lboost_filesystem"

# Compiled once into objects, then linked: the compilation takes minutes.
echo "compiling $out/bench.o (Pinocchio $version, algorithms instantiated from the headers)" >&2
# shellcheck disable=SC2086
"$cxx" $flags -c "$here/bench.cpp" -o "$out/bench.o"
# shellcheck disable=SC2086
"$cxx" "$out/bench.o" -o "$out/pinocchio_bench" $libs
echo "compiling $out/bench_lib.o (Pinocchio $version, libpinocchio_default's instantiations)" >&2
# shellcheck disable=SC2086
"$cxx" $flags -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -c "$here/bench.cpp" -o "$out/bench_lib.o"
# shellcheck disable=SC2086
"$cxx" "$out/bench_lib.o" -o "$out/pinocchio_bench_lib" $libs
printf '%s\n' "$cxx $flags" > "$out/flags.txt"
"$cxx" --version | head -n 1 >> "$out/flags.txt"
echo "done: $out/pinocchio_bench, $out/pinocchio_bench_lib" >&2
