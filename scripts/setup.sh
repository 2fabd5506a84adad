#!/usr/bin/env bash
# Idempotent set-up of a fresh machine: system libraries for headless rendering, the virtual environment at
# .venv, the CPU build of torch (before anything that depends on it, or pip pulls a multi-GB CUDA build), and
# the project with all its extras. Re-running it is cheap: the install is skipped while pyproject.toml is unchanged.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! dpkg -s libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null 2>&1; then
  echo "setup: installing Mesa's EGL and software GL driver for headless MuJoCo rendering (MUJOCO_GL=egl)"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri >/dev/null
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $($PY --version)"
  "$PY" -m venv .venv
fi
stamp=".venv/.csot-installed-$(sha256sum pyproject.toml | cut -c1-16)"
if [ ! -f "$stamp" ]; then
  log=.venv/setup.log
  echo "setup: installing torch 2.13.0 (CPU) and the project into .venv (log: $log)"
  if ! { .venv/bin/python -m pip install -q --upgrade pip &&
         .venv/bin/python -m pip install -q "torch==2.13.0" &&
         .venv/bin/python -m pip install -q -e ".[agent,external,dev]"; } >"$log" 2>&1; then
    tail -n 30 "$log"
    echo "setup: pip failed; the full log is $log" >&2
    exit 1
  fi
  rm -f .venv/.csot-installed-*
  touch "$stamp"
  echo "setup: installed $(.venv/bin/python -c 'import csot_bench, torch; print("csot-bench", csot_bench.__version__, "torch", torch.__version__)')"
fi
