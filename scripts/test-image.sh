#!/usr/bin/env bash
# Builds the two container images for real (docker/Dockerfile, docker/balancer.Dockerfile) with
# Debian's podman and checks what they run, without a container engine that can start them:
#
#   scripts/test-image.sh        as root; about 30 minutes on two cores (the image compiles
#                                the server); prints each step with the seconds since the start
#
# No registry is needed: the base image debian:bookworm-slim is made with debootstrap from the
# Debian mirror and imported into podman (once; later runs reuse it). The images are built with
# chroot isolation and vfs storage, then copied out of podman (`podman image mount`) and their
# own binaries are run under chroot, in a private network and mount namespace (so the fixed
# ports of the images, 50051 and 50061, collide with nothing on the machine):
#   - the server image's ENTRYPOINT and CMD, as the image's USER (checked to be unprivileged);
#   - its HEALTHCHECK command, which must report SERVING;
#   - an upload with the image's CLI, and queries whose .npy files must equal, byte for byte,
#     the host build's local computation (BUILD_DIR, default build/; built when missing);
#   - the balancer image: `nginx -t` on its config, then nginx itself in front of the server
#     (every upstream name resolving to it), and the same query through it;
#   - SIGTERM: the server drains and exits with status 0.
#
# Environment: GEODESIC_IMAGE_WORK, the work directory (default: a new one under /var/tmp,
# removed at the end unless KEEP_WORK=1); BUILD_DIR, the host build; REUSE_IMAGES=1 skips the
# builds when an earlier run left both images (to repeat the checks only; a real test builds).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
script="$root/scripts/test-image.sh"
server_image=localhost/geodesic:image-test
balancer_image=localhost/geodesic-balancer:image-test
base_image=docker.io/library/debian:bookworm-slim

pm() { podman --storage-driver=vfs "$@"; }
fail() {
  echo "test-image: FAIL: $*" >&2
  exit 1
}

# ---------------------------------------------------------------------------------------------
# Inside the private namespaces: run the images' contents. Arguments: the work directory.
if [ "${1:-}" = "--inside" ]; then
  work=$2
  start=$3
  step() { printf '[test-image %4ds] %s\n' $((SECONDS + start)) "$*"; }
  ip link set lo up
  server_root=$work/server-root
  balancer_root=$work/balancer-root
  for r in "$server_root" "$balancer_root"; do
    mount -t proc proc "$r/proc"
    mount --bind /dev "$r/dev"
  done
  # The image's configuration, as podman recorded it (written by the outer part).
  mapfile -t entrypoint < "$work/entrypoint"
  mapfile -t cmd < "$work/cmd"
  mapfile -t healthcheck < "$work/healthcheck"
  user=$(cat "$work/user")
  ids=$(awk -F: -v u="$user" '$1 == u {print $3 ":" $4}' "$server_root/etc/passwd")
  [ -n "$ids" ] || fail "the image's USER '$user' is not in its /etc/passwd"
  [ "${ids%%:*}" != 0 ] || fail "the image's USER '$user' is root"
  as_user() { chroot --userspec="$ids" "$server_root" "$@"; }
  # Runs a command every 0.2 s until it succeeds, at most `tries` times, keeping its output in
  # $last; fails the test when the process it needs (pid, with its log) exits meanwhile.
  until_ok() {
    local pid=$1 log=$2 tries=$3
    shift 3
    for _ in $(seq 1 "$tries"); do
      last=$("$@" 2>&1) && return 0
      kill -0 "$pid" 2> /dev/null || { cat "$log" >&2; fail "exited while waiting for: $*"; }
      sleep 0.2
    done
    return 1
  }

  step "server: ${entrypoint[*]} ${cmd[*]} (as $user, uid ${ids%%:*})"
  # chroot itself, not through as_user: a function in the background is a subshell, and the
  # pid must be the server's (chroot execs it), for the uid check and SIGTERM.
  chroot --userspec="$ids" "$server_root" "${entrypoint[@]}" "${cmd[@]}" 2> "$work/server.log" &
  server_pid=$!
  trap 'kill "$server_pid" 2>/dev/null || true' EXIT
  until_ok "$server_pid" "$work/server.log" 600 as_user "${healthcheck[@]}" ||
    { cat "$work/server.log" >&2; fail "HEALTHCHECK never passed: $last"; }
  health=$last
  grep -q SERVING <<<"$health" || fail "HEALTHCHECK passed without SERVING: $health"
  step "HEALTHCHECK (${healthcheck[*]}): $health"
  uid=$(awk '/^Uid:/ {print $2}' "/proc/$server_pid/status")
  [ "$uid" = "${ids%%:*}" ] || fail "the server runs as uid $uid, not ${ids%%:*}"
  step "the entrypoint runs as uid $uid ($user)"

  cp "$root/data/bunny.obj" "$server_root/tmp/bunny.obj"
  chmod 644 "$server_root/tmp/bunny.obj"
  id=$(as_user geodesic --server 127.0.0.1:50051 upload /tmp/bunny.obj | tail -1)
  [[ "$id" =~ ^[0-9a-f]{32}$ ]] || fail "upload printed no mesh id: $id"
  stored=$(find "$server_root/var/lib/geodesic" -name "$id.mesh" -user "${ids%%:*}")
  [ -n "$stored" ] || fail "the upload is not in the image's store /var/lib/geodesic"
  step "upload: mesh $id, stored in /var/lib/geodesic as $user"

  source_vertex=9631  # the source of data/bunny.ref (0-based)
  for method in fmm open-boundary; do
    "$work/host-geodesic" compute "$root/data/bunny.obj" --source "$source_vertex" \
      --method "$method" --output "$work/local-$method.npy" > /dev/null
    as_user geodesic --server 127.0.0.1:50051 compute --mesh-id "$id" --source "$source_vertex" \
      --method "$method" --output "/tmp/remote-$method.npy" > /dev/null
    cmp "$work/local-$method.npy" "$server_root/tmp/remote-$method.npy" ||
      fail "$method: the image's answer differs from the host build's"
    step "query ($method, source $source_vertex): equal to the host build's, byte for byte"
  done

  # The balancer image: its config as nginx itself checks it, with every upstream name of the
  # config resolving to the one server above.
  names=$(sed -n 's/^[[:space:]]*server[[:space:]]\+\([A-Za-z0-9.-]\+\):[0-9]\+.*/\1/p' \
    "$balancer_root/etc/nginx/nginx.conf" | sort -u)
  [ -n "$names" ] || fail "no upstream servers in the balancer's nginx.conf"
  for name in $names; do echo "127.0.0.1 $name" >> "$balancer_root/etc/hosts"; done
  chroot "$balancer_root" nginx -t > "$work/nginx-t.log" 2>&1 ||
    { cat "$work/nginx-t.log" >&2; fail "nginx -t failed in the balancer image"; }
  grep -q "test is successful" "$work/nginx-t.log" || fail "nginx -t: $(cat "$work/nginx-t.log")"
  step "balancer: nginx -t passes ($(echo $names))"
  mapfile -t balancer_cmd < "$work/balancer-cmd"
  chroot "$balancer_root" "${balancer_cmd[@]}" > "$work/nginx.log" 2>&1 &
  nginx_pid=$!
  trap 'kill "$nginx_pid" "$server_pid" 2>/dev/null || true' EXIT
  port=$(sed -n 's/^[[:space:]]*listen[[:space:]]\+\([0-9]\+\).*/\1/p' \
    "$balancer_root/etc/nginx/nginx.conf" | head -1)
  until_ok "$nginx_pid" "$work/nginx.log" 300 as_user geodesic --server "127.0.0.1:$port" \
    compute --mesh-id "$id" --source "$source_vertex" --method open-boundary \
    --output /tmp/balanced.npy ||
    { cat "$work/nginx.log" >&2; fail "no query through the balancer: $last"; }
  cmp "$work/local-open-boundary.npy" "$server_root/tmp/balanced.npy" ||
    fail "the answer through the balancer differs"
  step "balancer: ${balancer_cmd[*]} on port $port routes a query, equal to the host build's"
  kill -TERM "$nginx_pid"
  wait "$nginx_pid" || true

  kill -TERM "$server_pid"
  status=0
  wait "$server_pid" || status=$?
  trap - EXIT
  [ "$status" = 0 ] || { cat "$work/server.log" >&2; fail "the server exited with $status"; }
  grep -q "event=stopped" "$work/server.log" || fail "no event=stopped in the server's log"
  step "SIGTERM: the server drained and exited with status 0"
  exit 0
fi

# ---------------------------------------------------------------------------------------------
[ "$(id -u)" -eq 0 ] || fail "run as root (podman's vfs storage, chroot and namespaces need it)"
SECONDS=0
step() { printf '[test-image %4ds] %s\n' "$SECONDS" "$*"; }
cd "$root"

missing=()
for tool in podman debootstrap; do command -v "$tool" > /dev/null || missing+=("$tool"); done
if [ ${#missing[@]} -gt 0 ]; then
  step "apt-get install ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ -n "${GEODESIC_IMAGE_WORK:-}" ]; then
  work=$GEODESIC_IMAGE_WORK
  mkdir -p "$work"
else
  work=$(mktemp -d /var/tmp/geodesic-image-test-XXXXXX)
fi
cleanup() {
  [ "${KEEP_WORK:-0}" = 1 ] || [ -n "${GEODESIC_IMAGE_WORK:-}" ] || rm -rf "$work"
}
trap cleanup EXIT
step "work directory $work"

# The host build the images' answers are compared with.
BUILD_DIR=${BUILD_DIR:-build}
if [ ! -x "$BUILD_DIR/client/cli/geodesic" ]; then
  step "building the host CLI in $BUILD_DIR"
  [ -f "$BUILD_DIR/build.ninja" ] || cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build "$BUILD_DIR" --target geodesic
fi
cp "$BUILD_DIR/client/cli/geodesic" "$work/host-geodesic"

# podman's default per-container ulimits cannot be set by this kernel's cgroup setup.
printf '[containers]\ndefault_ulimits = []\n' > "$work/containers.conf"
export CONTAINERS_CONF=$work/containers.conf

if pm image exists "$base_image"; then
  step "base image $base_image present"
else
  step "debootstrap --variant=minbase bookworm (the base image)"
  rm -rf "$work/rootfs"
  debootstrap --variant=minbase bookworm "$work/rootfs" http://deb.debian.org/debian \
    > "$work/debootstrap.log" 2>&1 || { tail -20 "$work/debootstrap.log" >&2; fail "debootstrap"; }
  tar -C "$work/rootfs" -c . | pm import - debian:bookworm > "$work/import.log" 2>&1
  pm tag debian:bookworm "$base_image"
  rm -rf "$work/rootfs"
  step "imported as $base_image"
fi

# --format docker keeps HEALTHCHECK (the OCI format has no field for it).
build() {
  local log=$1
  shift
  pm build --isolation chroot --network host --pull=never --format docker "$@" > "$log" 2>&1 ||
    { tail -40 "$log" >&2; fail "podman build $*"; }
}
if [ "${REUSE_IMAGES:-0}" = 1 ] && pm image exists "$server_image" &&
  pm image exists "$balancer_image"; then
  step "REUSE_IMAGES=1: checking the images an earlier run built ($server_image, $balancer_image)"
else
  step "building docker/Dockerfile (compiles the server; the longest step)"
  build "$work/build-server.log" --ignorefile docker/Dockerfile.dockerignore \
    -f docker/Dockerfile -t "$server_image" .
  step "built $server_image ($(pm image inspect --format '{{.Size}}' "$server_image" |
    awk '{printf "%d MB", $1 / 1e6}'))"
  step "building docker/balancer.Dockerfile"
  build "$work/build-balancer.log" -f docker/balancer.Dockerfile -t "$balancer_image" docker
  step "built $balancer_image"
fi

# The images' configuration, one argument per line, for the part that runs them.
pm image inspect "$server_image" > "$work/server-inspect.json"
pm image inspect "$balancer_image" > "$work/balancer-inspect.json"
python3 - "$work" << 'EOF'
import json, sys
work = sys.argv[1]
def config(name):
    image = json.load(open(f"{work}/{name}-inspect.json"))[0]
    return image, image.get("Config") or {}
server, server_config = config("server")
# podman keeps it beside Config ("Healthcheck"); Docker's inspect puts it inside Config.
healthcheck = server.get("Healthcheck") or server_config.get("Healthcheck") or {}
test = healthcheck.get("Test") or []
if not test or test[0] not in ("CMD", "CMD-SHELL"):
    sys.exit(f"test-image: FAIL: the server image has no HEALTHCHECK CMD: {healthcheck}")
health = test[1:] if test[0] == "CMD" else ["/bin/sh", "-c", test[1]]
_, balancer_config = config("balancer")
for name, values in (("entrypoint", server_config.get("Entrypoint") or []),
                     ("cmd", server_config.get("Cmd") or []),
                     ("healthcheck", health),
                     ("balancer-cmd", balancer_config.get("Cmd") or [])):
    if not values:
        sys.exit(f"test-image: FAIL: the image has no {name}")
    with open(f"{work}/{name}", "w") as out:
        out.write("\n".join(values) + "\n")
with open(f"{work}/user", "w") as out:
    out.write(server_config.get("User") or "root")
EOF

for pair in "server:$server_image" "balancer:$balancer_image"; do
  name=${pair%%:*}
  image=${pair#*:}
  mounted=$(pm image mount "$image")
  rm -rf "$work/$name-root"
  cp -a "$mounted/." "$work/$name-root"
  pm image unmount "$image" > /dev/null
done
step "copied both images' file systems out of podman"

unshare --net --mount --fork "$script" --inside "$work" "$SECONDS"
step "PASS in ${SECONDS}s"
