#!/usr/bin/env bash
# The check a development machine cannot fool: builds a bare Debian 12 root with
# debootstrap (variant minbase, plus git and the CA certificates, nothing else), clones
# this repository's committed HEAD into it (as CI clones main: uncommitted changes are
# not part of the check) and runs .ci/run there, so that every package a step needs
# must come from scripts/install_deps.sh.
#
# Usage: scripts/fresh_check.sh [--root DIR] [--keep] [--no-pty] [--mirror URL] [-- COMMAND...]
#   --root DIR    where the root is built (default: a new folder under /var/tmp)
#   --keep        leave the root in place afterwards (default: removed when it passes)
#   --no-pty      do not mount /dev/pts: the tests that need a terminal must skip
#   --mirror URL  the Debian archive (default http://deb.debian.org/debian)
#   COMMAND       what to run in the clone instead of .ci/run (e.g. bash scripts/test.sh)
# Needs root. Prints each step's time; the whole log is in DIR/fresh_check.log.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
root_dir=""
keep=0
pty=1
mirror="http://deb.debian.org/debian"
command=(.ci/run)
while [ $# -gt 0 ]; do
  case "$1" in
    --root) root_dir="$2"; shift 2 ;;
    --keep) keep=1; shift ;;
    --no-pty) pty=0; shift ;;
    --mirror) mirror="$2"; shift 2 ;;
    --) shift; command=("$@"); break ;;
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "fresh_check: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [ "$(id -u)" -ne 0 ]; then
  echo "fresh_check: needs root (debootstrap, chroot and mounts)" >&2
  exit 2
fi
if ! command -v debootstrap >/dev/null 2>&1; then
  echo "fresh_check: installing debootstrap"
  DEBIAN_FRONTEND=noninteractive apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap
fi
if [ -z "$root_dir" ]; then root_dir="$(mktemp -d /var/tmp/quadsim-fresh.XXXXXX)"; fi
mkdir -p "$root_dir"
# The folder is the root's "/": mode 755 as on a real machine (mktemp makes it 700, and then
# no user but root can reach /bin/sh inside: munge's set-up, run as user munge, fails).
chmod 755 "$root_dir"
root_dir="$(cd "$root_dir" && pwd)"
log="$root_dir/fresh_check.log"
: > "$log"

mounted=()
cleanup() {
  local status=$?
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do umount -l "${mounted[i]}" 2>/dev/null || true; done
  if [ "$status" -eq 0 ] && [ "$keep" -eq 0 ]; then
    rm -rf --one-file-system "$root_dir"
  else
    echo "fresh_check: the root is kept in $root_dir (log: $log)"
  fi
}
trap cleanup EXIT
mount_in_root() {  # mount_in_root TARGET ARGS...: mounts under the root and remembers it
  local target="$root_dir/$1"
  shift
  mkdir -p "$target"
  mount "$@" "$target"
  mounted+=("$target")
}

start=$SECONDS
step() {
  local begin=$SECONDS
  echo "== fresh_check: $1"
  shift
  "$@" >>"$log" 2>&1 || { local s=$?; tail -n 60 "$log"; echo "== fresh_check: FAILED after $((SECONDS - begin)) s" >&2; exit "$s"; }
  echo "== fresh_check: took $((SECONDS - begin)) s"
}

if [ ! -x "$root_dir/bin/bash" ]; then
  step "debootstrap bookworm (minbase, git, ca-certificates) into $root_dir" \
    debootstrap --variant=minbase --include=git,ca-certificates bookworm "$root_dir" "$mirror"
fi
cp /etc/resolv.conf "$root_dir/etc/resolv.conf" 2>/dev/null || true
mount_in_root proc -t proc proc
mount_in_root sys -t sysfs sysfs
# A booted Debian has its control groups mounted (by systemd); slurmd needs them.
if mountpoint -q /sys/fs/cgroup; then mount_in_root sys/fs/cgroup --rbind /sys/fs/cgroup; fi
mount_in_root dev/shm -t tmpfs -o mode=1777 tmpfs  # Open MPI's shared-memory transport
if [ "$pty" -eq 1 ]; then mount_in_root dev/pts -t devpts -o newinstance,ptmxmode=0666 devpts; fi

rm -rf "$root_dir/work/quadsim"
mkdir -p "$root_dir/work"
step "clone $(git -C "$repo" rev-parse --short HEAD) into the root" git clone -q --no-local "$repo" "$root_dir/work/quadsim"

begin=$SECONDS
echo "== fresh_check: ${command[*]} in the clone (output also in $log)"
set +e
chroot "$root_dir" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
  LANG=C.UTF-8 TERM=dumb /bin/bash -c 'cd /work/quadsim && "$@"' bash "${command[@]}" 2>&1 | tee -a "$log" | grep --line-buffered '^== ci\|^fuzz_\|tests passed\|tests failed\|^install_deps'
status=${PIPESTATUS[0]}
set -e
echo "== fresh_check: ${command[*]} exited $status after $((SECONDS - begin)) s; all in $((SECONDS - start)) s"
exit "$status"
