#!/usr/bin/env bash
# Create .venv (if missing) and install the project with its test tools; torch pinned by constraints.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  # libosmesa6: headless MuJoCo rendering; libportaudio2: the ear microphones (sounddevice).
  if ! dpkg -s libosmesa6 libportaudio2 >/dev/null 2>&1; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libosmesa6 libportaudio2 >/dev/null
  fi
fi
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --upgrade pip
.venv/bin/pip install -q -c constraints.txt torch==2.13.0
.venv/bin/pip install -q -c constraints.txt -e ".[dev,robot,scale]"
