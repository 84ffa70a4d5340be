#!/usr/bin/env bash
# Sets up the rig on this machine: project venv with pinned packages, CMake export repair, colcon build.
# Idempotent: each step is skipped when its inputs have not changed since it last succeeded.
# Any failure stops with the step named, its log, and what to do; the workspace is then marked not ready,
# so no later command runs on a half-built rig.
#
#   setup/setup.sh            set up (quiet when everything is up to date)
#   setup/setup.sh --relock   re-resolve requirements.txt into constraints.txt (then set up)
#
# Environment: FREEFALL_PYTHON (interpreter for the venv, default python3; set, it makes a venv of another
#              interpreter anew),
#              FREEFALL_CONSTRAINTS (pin file, default setup/constraints.txt).
set -uo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
ws="$root/ros_ws"
logdir="$ws/log/setup"
ready="$venv/.freefall-ready"
python=${FREEFALL_PYTHON:-python3}
requirements="$root/setup/requirements.txt"
constraints=${FREEFALL_CONSTRAINTS:-$root/setup/constraints.txt}
packages=(freefall_interfaces freefall_common freefall_sim freefall_monitor freefall_studies freefall_rig freefall_console)
nsteps=8
stepno=0

say() { printf 'freefall setup: %s\n' "$*" >&2; }

# fail STEP_NAME LOG HINT: report the failed step and mark the rig not ready.
fail() {
  rm -f "$ready"
  say "step $stepno/$nsteps '$1' FAILED."
  if [ -n "$2" ] && [ -s "$2" ]; then
    say "last lines of its log ($2):"
    tail -n 25 "$2" | sed 's/^/    /' >&2
  fi
  say "what to do: $3"
  exit 1
}

# run STEP_NAME HINT CMD...: run CMD with its output in the step's log, showing the step and its time; fail with
# HINT on error. Steps with nothing to do are skipped silently, so an up-to-date rig sets up quietly.
run() {
  local name=$1 hint=$2 log began
  shift 2
  log="$logdir/$(printf '%s' "$name" | tr ' /' '__').log"
  began=$SECONDS
  printf 'freefall setup: step %d/%d: %s ...\n' "$stepno" "$nsteps" "$name" >&2
  if ! "$@" >"$log" 2>&1; then
    fail "$name" "$log" "$hint"
  fi
  printf 'freefall setup: step %d/%d: %s done (%d s)\n' "$stepno" "$nsteps" "$name" $((SECONDS - began)) >&2
}

hash_of() { sha256sum | cut -c1-64; }

mkdir -p "$logdir"
exec 9>"$ws/log/.setup.lock"
flock 9  # one setup at a time (parallel CI jobs, two shells)

# Inputs of the build: when neither they nor the venv's interpreter changed, the rig is ready as it is.
hash_inputs() {
  pip_hash=$(cat "$requirements" "$constraints" 2>/dev/null | hash_of)
  src_hash=$( { echo "$pip_hash"; cd "$root" && find "${packages[@]}" setup/setup.sh setup/env.sh setup/fastdds_loopback.xml setup/dask.yaml -type f \
    ! -path '*/__pycache__/*' ! -name '*.pyc' -print0 | sort -z | xargs -0 sha256sum; } | hash_of)
}
hash_inputs
# FREEFALL_PYTHON names another interpreter than the venv's (the one asked for when it was made, kept beside it):
# the venv is made anew from it. Unset, the venv stays whatever python3 is on PATH in this shell.
other_python_asked() {
  [ -n "${FREEFALL_PYTHON:-}" ] && [ "$(cat "$venv/.freefall-python" 2>/dev/null)" != "$FREEFALL_PYTHON" ]
}
if [ "${1:-}" != "--relock" ] && [ -x "$venv/bin/python" ] && [ "$(cat "$ready" 2>/dev/null)" = "$src_hash" ] &&
  ! other_python_asked; then
  exit 0
fi

# --- 1. interpreter and system prerequisites -----------------------------------------------
stepno=1
command -v "$python" >/dev/null 2>&1 ||
  fail "find Python" "" "install Python 3.11-3.13 or set FREEFALL_PYTHON to one (ROS 2 Jazzy wheels exist for cp311-cp313)."
pyver=$("$python" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null) ||
  fail "find Python" "" "'$python' does not run; set FREEFALL_PYTHON to a working Python 3.11-3.13."
case "$pyver" in
  3.11|3.12|3.13) ;;
  *) fail "find Python" "" "'$python' is Python $pyver; ROS 2 Jazzy wheels need 3.11-3.13 (set FREEFALL_PYTHON)." ;;
esac
# What the build needs from the system besides Python (pip brings everything else), each with its apt package.
missing=()
command -v cmake >/dev/null 2>&1 || missing+=("cmake (apt install cmake)")
{ command -v c++ || command -v g++ || command -v clang++; } >/dev/null 2>&1 ||
  missing+=("a C++ compiler (apt install g++)")
command -v make >/dev/null 2>&1 || command -v ninja >/dev/null 2>&1 || missing+=("make (apt install make)")
"$python" -c 'import ensurepip, venv' >/dev/null 2>&1 ||
  missing+=("venv support for $python (apt install python3-venv, or python$pyver-venv)")
if [ ${#missing[@]} -gt 0 ]; then
  fail "check prerequisites" "" "install $(printf '%s; ' "${missing[@]}" | sed 's/; $//'), then run setup again."
fi

# --- relock (optional) ----------------------------------------------------------------------
if [ "${1:-}" = "--relock" ]; then
  tmp=$(mktemp -d)
  run "relock" "check requirements.txt; the registry must serve every package." \
    bash -c "'$python' -m venv '$tmp/venv' && '$tmp/venv/bin/pip' install -r '$requirements' &&
             '$tmp/venv/bin/pip' freeze --exclude-editable > '$tmp/constraints.txt'"
  { printf '# Exact versions of every package of the rig venv, resolved from requirements.txt on %s\n' "$(date -u +%F)"
    printf '# with Python %s. Regenerate: setup/setup.sh --relock\n' "$pyver"
    cat "$tmp/constraints.txt"; } >"$constraints"
  rm -rf "$tmp"
  say "wrote $constraints"
  hash_inputs
fi

# --- 2. venv --------------------------------------------------------------------------------
stepno=2
if [ ! -x "$venv/bin/python" ] || [ "$("$venv/bin/python" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)" != "$pyver" ] ||
  other_python_asked; then
  rm -rf "$venv"
  run "create venv" "'$python -m venv' must work (Debian: apt install python3-venv); then run setup again." \
    "$python" -m venv "$venv"
  printf '%s\n' "$python" > "$venv/.freefall-python"
fi
# The venv holds the package.xml of every ROS package it installed: keep colcon and rosdep from crawling it.
touch "$venv/COLCON_IGNORE"

# --- 3. Python packages ---------------------------------------------------------------------
stepno=3
[ -r "$constraints" ] || fail "install Python packages" "" "the pin file $constraints is missing; restore it from git or run setup/setup.sh --relock."
if [ "$(cat "$venv/.freefall-pip" 2>/dev/null)" != "$pip_hash" ]; then
  rm -f "$venv/.freefall-pip" "$ready"
  run "install Python packages" \
    "a pin in $constraints may not exist on the registry or the network is down: fix the pin (or run setup/setup.sh --relock), then run setup again." \
    "$venv/bin/pip" install --no-input -r "$requirements" -c "$constraints"
  echo "$pip_hash" >"$venv/.freefall-pip"
fi
# The rig's Dask settings (setup/dask.yaml), where every dask process of this venv reads them, below a user's
# own (~/.config/dask and DASK_* variables override them).
mkdir -p "$venv/etc/dask" && ln -sfn "$root/setup/dask.yaml" "$venv/etc/dask/freefall.yaml"

# --- 4. CMake export repair -----------------------------------------------------------------
# The Jazzy wheels' *__rosidl_generator_pyExport.cmake name the wheel builder's include paths; point them at
# this interpreter's Python and numpy headers, or CMake's generate step fails on non-existent paths.
stepno=4
run "repair CMake exports" "the venv looks broken: delete .venv and run setup again." \
  "$venv/bin/python" - "$venv" <<'PY'
import pathlib, re, sys, sysconfig
import numpy
venv = pathlib.Path(sys.argv[1])
py_inc = sysconfig.get_paths()["include"]
np_inc = numpy.get_include()
for f in (venv / "share").glob("*/cmake/*__rosidl_generator_pyExport.cmake"):
    text = f.read_text()
    new = re.sub(r"/opt/python/[^;\"]*?/numpy/_core/include", np_inc, text)
    new = re.sub(r"/opt/python/[^;\"/]+/include/python3\.\d+", py_inc, new)
    if new != text:
        f.write_text(new)
        print("repaired", f)
PY

# --- 5. colcon build ------------------------------------------------------------------------
stepno=5
if [ "$(cat "$ws/install/.freefall-build" 2>/dev/null)" != "$src_hash" ]; then
  rm -f "$ws/install/.freefall-build" "$ready"
  # ament_python installs copy files and never delete one: a module removed from a package would live on in
  # install/. The Python packages build in seconds, so they are built afresh (the interfaces incrementally).
  for pkg in "${packages[@]}"; do
    [ -f "$root/$pkg/setup.py" ] && rm -rf "$ws/build/$pkg" "$ws/install/$pkg"
  done
  package_dirs=()
  for pkg in "${packages[@]}"; do package_dirs+=("$root/$pkg"); done  # the packages where they are: no links
  # Installed with their bytecode, whatever PYTHONDONTWRITEBYTECODE says (CI images often set it): setuptools
  # skips the compile when it is set, and then every node, CLI and test process compiled the rig's modules
  # (the generated message classes among them) from source at each import: 0.1-0.4 s of each sim's start.
  run "colcon build" "read the log above; fix the package it names, then run setup again." \
    env -u PYTHONDONTWRITEBYTECODE -C "$ws" CMAKE_PREFIX_PATH="$venv" AMENT_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH" VIRTUAL_ENV="$venv" \
    "$venv/bin/colcon" build --event-handlers console_direct+ --base-paths "${package_dirs[@]}" \
    --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$venv/bin/python" -DPython3_FIND_VIRTUALENV=ONLY
  echo "$src_hash" >"$ws/install/.freefall-build"
fi

# --- 6. check the environment ---------------------------------------------------------------
stepno=6
run "check environment" "the build did not produce importable packages: delete ros_ws/build ros_ws/install and run setup again." \
  bash -c ". '$root/setup/env.sh' && cd / && python -c 'import rclpy, rosbags, scipy, freefall_interfaces.msg, freefall_common, freefall_sim, freefall_monitor, freefall_studies, freefall_rig, freefall_console'"

# --- 7. compile the model ------------------------------------------------------------------
# Short offline runs fill the numba cache (.cache/numba) with every kernel, so that no node or test pays a compile.
stepno=7
run "compile the model" "the model's kernels did not compile: read the numba error above." \
  bash -c ". '$root/setup/env.sh' && cd / && python -c 'from freefall_sim.model.extension import fill_cache; fill_cache()'"

# --- 8. a browser for the console's test ------------------------------------------------------------
# tests/test_console.py drives the operator console in headless Chromium. Installed here where setup can (root
# and apt); FREEFALL_REQUIRE_BROWSER=1 (CI) makes its absence an error instead of a skipped test.
stepno=8
if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    run "install chromium for the console test" "apt could not install chromium and chromium-driver; install them, then run setup again." \
      bash -c 'export DEBIAN_FRONTEND=noninteractive; apt-get install -y --no-install-recommends chromium chromium-driver ||
               { apt-get update && apt-get install -y --no-install-recommends chromium chromium-driver; }'
  elif [ "${FREEFALL_REQUIRE_BROWSER:-0}" = 1 ]; then
    fail "find chromium" "" "install chromium and chromium-driver (apt install chromium chromium-driver), then run setup again."
  else
    say "the console's browser test needs chromium and chromium-driver (apt install chromium chromium-driver); without them it is skipped."
  fi
fi

echo "$src_hash" >"$ready"
