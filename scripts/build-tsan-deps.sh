#!/usr/bin/env bash
# Builds ThreadSanitizer-instrumented Abseil, protobuf and gRPC from Debian bookworm's own source
# packages, at exactly the versions of the installed runtime libraries, into a prefix that
# `scripts/sanitize.sh thread-service` builds the service tests against.
#
#   scripts/build-tsan-deps.sh [--prefix DIR] [--jobs N]
#
# Why: Debian's libgrpc, libprotobuf and libabsl are not built with -fsanitize=thread, so TSan
# cannot see the orderings their mutexes, atomics and completion queues establish, and every
# hand-over between a gRPC thread and ours looks like a race (docs/reliability.md, "Sanitizer
# results"). Rebuilt from the same Debian sources (Debian's patches applied by dpkg-source), the
# libraries behave like the system ones and TSan sees inside them.
#
# Prefix: --prefix, else $GEODESIC_TSAN_DEPS, else $HOME/.cache/geodesic-tsan-deps. Layout:
#   DIR/{include,lib,bin}  the installed libraries, headers, protoc and grpc_cpp_plugin
#   DIR/src                Debian's source packages (.dsc, .orig.tar.gz, .debian.tar.xz)
#   DIR/trees              extracted sources and build trees (removable once built)
#   DIR/stamps             one file per installed package and version: that package is skipped
# Idempotent: a package whose stamp exists is not rebuilt; delete DIR/stamps/NAME-* to redo one
# (and the packages after it: abseil, protobuf, grpc).
#
# Needs: deb-src entries for bookworm (added as /etc/apt/sources.list.d/debian-src.sources if
# apt has none), and the build tools and libraries gRPC takes from the system, installed with
# apt-get when missing: build-essential cmake ninja-build dpkg-dev pkg-config libssl-dev
# libc-ares-dev libre2-dev zlib1g-dev (plus ccache if present, used to speed up rebuilds).
# Runs as root, or with sudo for apt-get.
set -euo pipefail

prefix=${GEODESIC_TSAN_DEPS:-$HOME/.cache/geodesic-tsan-deps}
jobs=${GEODESIC_SANITIZE_JOBS:-$(nproc)}
while [ $# -gt 0 ]; do
  case "$1" in
    --prefix) prefix=$2; shift 2 ;;
    --prefix=*) prefix=${1#--prefix=}; shift ;;
    --jobs) jobs=$2; shift 2 ;;
    --jobs=*) jobs=${1#--jobs=}; shift ;;
    *) echo "usage: $0 [--prefix DIR] [--jobs N]" >&2; exit 2 ;;
  esac
done
mkdir -p "$prefix"
prefix=$(cd "$prefix" && pwd)
mkdir -p "$prefix/src" "$prefix/trees" "$prefix/stamps"

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive

# Progress goes to stderr: fetch() returns its result on stdout.
log() { echo "build-tsan-deps: $*" >&2; }

# --- Build tools and the libraries gRPC takes from the system (not instrumented; see
# docs/reliability.md for what that leaves uncovered).
build_packages=(build-essential cmake ninja-build dpkg-dev pkg-config
                libssl-dev libc-ares-dev libre2-dev zlib1g-dev)
missing=()
for p in "${build_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
apt_updated=0
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  $SUDO apt-get update -qq
  apt_updated=1
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# --- Versions: those of the installed runtime libraries, so the instrumented copies are the same
# code as what the release binaries load. The source version (without a binNMU suffix such as
# +b1) is what `apt-get source` takes.
source_version() {
  local v
  v=$(dpkg-query -W -f='${source:Version}' "$1" 2>/dev/null || true)
  if [ -z "$v" ]; then
    echo "build-tsan-deps: $1 is not installed; run scripts/install-deps.sh first" >&2
    exit 1
  fi
  echo "$v"
}
absl_version=$(source_version libabsl20220623)
protobuf_version=$(source_version libprotobuf32)
grpc_version=$(source_version libgrpc++1.51)

# Flags for every instrumented library: TSan, debug info for symbolised reports, -O1 (TSan's
# recommended level; also the quickest to compile). Abseil's options.h is pinned by Debian's
# configure.diff (absl::optional etc., never std::), so the C++ standard does not change its ABI;
# C++17 is what Debian builds Abseil with and what the project uses.
san_flags="-fsanitize=thread -O1 -g"
cmake_common=(
  -G Ninja
  -DCMAKE_BUILD_TYPE=None
  -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++
  "-DCMAKE_C_FLAGS=$san_flags" "-DCMAKE_CXX_FLAGS=$san_flags"
  -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread
  -DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=thread
  -DCMAKE_CXX_STANDARD=17
  -DBUILD_SHARED_LIBS=ON
  -DCMAKE_INSTALL_PREFIX="$prefix"
  -DCMAKE_INSTALL_LIBDIR=lib
  -DCMAKE_PREFIX_PATH="$prefix"
  # The installed libraries find each other in the prefix, never the system copies with the
  # same sonames (libabsl_*.so.20220623).
  -DCMAKE_INSTALL_RPATH="$prefix/lib"
  -DCMAKE_BUILD_WITH_INSTALL_RPATH=OFF
  # Only ever look in the prefix for Abseil and protobuf config files, not in /usr.
  -DCMAKE_FIND_PACKAGE_PREFER_CONFIG=ON
)
command -v ccache >/dev/null && cmake_common+=(-DCMAKE_C_COMPILER_LAUNCHER=ccache
                                               -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

# fetch SOURCE VERSION: Debian's source package into DIR/src (download only, no build-deps).
fetch() {
  local name=$1 version=$2 dsc
  dsc="$prefix/src/${name}_${version#*:}.dsc"
  if [ ! -f "$dsc" ]; then
    if ! grep -rqs '^Types:.*deb-src\|^deb-src ' /etc/apt/sources.list /etc/apt/sources.list.d/; then
      # bookworm's main and security archives, as /etc/apt/sources.list.d/debian.sources has
      # them for binaries.
      log "adding deb-src entries (/etc/apt/sources.list.d/debian-src.sources)"
      $SUDO tee /etc/apt/sources.list.d/debian-src.sources >/dev/null <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb-src
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
      apt_updated=0
    fi
    if [ "$apt_updated" -eq 0 ]; then
      $SUDO apt-get update -qq
      apt_updated=1
    fi
    log "fetching $name $version"
    (cd "$prefix/src" && apt-get source --download-only "$name=$version" >&2)
  fi
  echo "$dsc"
}

# extract DSC DIR: Debian's orig tarball with Debian's patches applied (dpkg-source -x).
extract() {
  local dsc=$1 dir=$2
  rm -rf "$dir"
  dpkg-source -x "$dsc" "$dir" >/dev/null
}

stamp_ok() { [ -f "$prefix/stamps/$1" ]; }
stamp() { printf '%s\n' "flags: $san_flags" "date: $(date -u +%FT%TZ)" >"$prefix/stamps/$1"; }

# timed NAME COMMAND...: runs the command and logs its wall time (the build times in
# docs/reliability.md come from these lines).
timed() {
  local name=$1 start end
  shift
  start=$(date +%s)
  "$@"
  end=$(date +%s)
  log "$name built and installed in $((end - start)) s"
}

build_abseil() {
  local src=$prefix/trees/abseil-src build=$prefix/trees/abseil-build
  extract "$(fetch abseil "$absl_version")" "$src"
  rm -rf "$build"
  cmake -S "$src" -B "$build" "${cmake_common[@]}" -DBUILD_TESTING=OFF -DABSL_PROPAGATE_CXX_STD=ON
  cmake --build "$build" -j "$jobs"
  cmake --install "$build"
}

build_protobuf() {
  local src=$prefix/trees/protobuf-src build=$prefix/trees/protobuf-build
  extract "$(fetch protobuf "$protobuf_version")" "$src"
  rm -rf "$build"
  # Debian builds protobuf with autotools; its CMake build is the same sources and also installs
  # the protobuf-config.cmake that gRPC's build and ours find. protoc is built too (gRPC's
  # codegen and the project's proto/ need the protobuf::protoc target).
  cmake -S "$src" -B "$build" "${cmake_common[@]}" -Dprotobuf_BUILD_TESTS=OFF \
    -Dprotobuf_BUILD_SHARED_LIBS=ON -Dprotobuf_WITH_ZLIB=ON -Dprotobuf_BUILD_PROTOC_BINARIES=ON
  cmake --build "$build" -j "$jobs"
  cmake --install "$build"
}

build_grpc() {
  local src=$prefix/trees/grpc-src build=$prefix/trees/grpc-build
  extract "$(fetch grpc "$grpc_version")" "$src"
  # grpc_unsecure and grpc++_unsecure are the same core compiled again without TLS, a large part
  # of the build, and the project links grpc++ only: they are neither built nor installed. The
  # edit is checked, so a gRPC whose CMakeLists.txt differs fails here instead of silently.
  local n
  sed -i -z 's/if(gRPC_INSTALL)\n  install(TARGETS \(grpc_unsecure\|grpc++_unsecure\) EXPORT/set_target_properties(\1 PROPERTIES EXCLUDE_FROM_ALL TRUE)\nif(FALSE)\n  install(TARGETS \1 EXPORT/g' \
    "$src/CMakeLists.txt"
  n=$(grep -c '^set_target_properties(grpc\(++\)\?_unsecure PROPERTIES EXCLUDE_FROM_ALL TRUE)$' \
    "$src/CMakeLists.txt" || true)
  if [ "$n" != 2 ]; then
    echo "build-tsan-deps: gRPC's CMakeLists.txt is not the expected one (unsecure targets: $n)" >&2
    exit 1
  fi
  rm -rf "$build"
  # Providers as in Debian's debian/rules: everything from packages; Abseil and protobuf from
  # the prefix (CONFIG, found through CMAKE_PREFIX_PATH), c-ares, RE2, OpenSSL and zlib from the
  # system. Only the C++ plugin among the code generators.
  cmake -S "$src" -B "$build" "${cmake_common[@]}" \
    -DgRPC_INSTALL=ON -DgRPC_BUILD_TESTS=OFF -DgRPC_BUILD_CODEGEN=ON -DgRPC_BUILD_CSHARP_EXT=OFF \
    -DgRPC_BACKWARDS_COMPATIBILITY_MODE=OFF \
    -DgRPC_ABSL_PROVIDER=package -DgRPC_PROTOBUF_PROVIDER=package \
    -DgRPC_PROTOBUF_PACKAGE_TYPE=CONFIG \
    -DgRPC_CARES_PROVIDER=package -DgRPC_RE2_PROVIDER=package -DgRPC_SSL_PROVIDER=package \
    -DgRPC_ZLIB_PROVIDER=package -DgRPC_BENCHMARK_PROVIDER=none \
    -DgRPC_BUILD_GRPC_CPP_PLUGIN=ON -DgRPC_BUILD_GRPC_CSHARP_PLUGIN=OFF \
    -DgRPC_BUILD_GRPC_NODE_PLUGIN=OFF -DgRPC_BUILD_GRPC_OBJECTIVE_C_PLUGIN=OFF \
    -DgRPC_BUILD_GRPC_PHP_PLUGIN=OFF -DgRPC_BUILD_GRPC_PYTHON_PLUGIN=OFF \
    -DgRPC_BUILD_GRPC_RUBY_PLUGIN=OFF
  cmake --build "$build" -j "$jobs"
  cmake --install "$build"
}

# In dependency order; once one package is rebuilt, the ones after it are rebuilt too, so none
# stays linked against a copy that has been replaced.
rebuilt=0
for pkg in abseil protobuf grpc; do
  case "$pkg" in
    abseil) version=$absl_version ;;
    protobuf) version=$protobuf_version ;;
    grpc) version=$grpc_version ;;
  esac
  name="$pkg-$version"
  if [ "$rebuilt" -eq 0 ] && stamp_ok "$name"; then
    log "$name: already built ($prefix/stamps/$name)"
    continue
  fi
  log "$name: building with '$san_flags' into $prefix (-j $jobs)"
  rm -f "$prefix/stamps/$pkg-"*
  timed "$name" "build_$pkg"
  stamp "$name"
  rebuilt=1
done
log "done: $prefix"
