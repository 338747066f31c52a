#!/usr/bin/env bash
# Checks that `scripts/install-deps.sh --runtime` installs every shared library the given
# binaries load: each library's Debian package must be in the dependency closure of the runtime
# package list. This is what keeps docker/Dockerfile's runtime stage honest without a Docker
# engine; ctest runs it on the built geodesic-server and geodesic (service_runtime_deps_test).
#   docker/check-runtime-deps.sh BINARY...
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 BINARY..." >&2; exit 2; }
root=$(cd "$(dirname "$0")/.." && pwd)

# The runtime list, as the installer defines it.
runtime=$(bash -c 'source <(sed -n "/^runtime_packages=/p" "$1"); echo "${runtime_packages[@]}"' \
  _ "$root/scripts/install-deps.sh")
[ -n "$runtime" ] || { echo "no runtime_packages in scripts/install-deps.sh" >&2; exit 1; }

# shellcheck disable=SC2086
closure=$(apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks \
  --no-replaces --no-enhances $runtime 2>/dev/null | grep -v '^ ' | sed 's/:.*//' | sort -u)

# Every library the binaries load, then one dpkg query for all of them (dpkg -S is slow per call).
# With usrmerge a library may be registered under /lib or /usr/lib: ask for both spellings.
mapfile -t libraries < <(for binary in "$@"; do ldd "$binary" | awk '$3 ~ /^\// {print $3}'; done |
  sort -u)
candidates=()
for library in "${libraries[@]}"; do
  real=$(readlink -f "$library")
  candidates+=("$real" "${real#/usr}" "/usr${real#/usr}")
done
owners=$(dpkg -S "${candidates[@]}" 2>/dev/null || true)  # "package:arch: path" per line found

status=0
for library in "${libraries[@]}"; do
  real=$(readlink -f "$library")
  package=$(awk -F': ' -v a="$real" -v b="${real#/usr}" '$2 == a || $2 == b {print $1; exit}' \
    <<<"$owners" | sed 's/:.*//')
  if [ -z "$package" ]; then
    echo "$library belongs to no Debian package" >&2
    status=1
  elif ! grep -qx "$package" <<<"$closure"; then
    echo "$library (package $package) is not installed by install-deps.sh --runtime" >&2
    status=1
  fi
done
[ "$status" -eq 0 ] && echo "runtime packages cover every library of: $*"
exit "$status"
