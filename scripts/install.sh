#!/usr/bin/env bash
# Installs torchlight, its op library and its test tools on a fresh Debian/Ubuntu machine.
#   bash scripts/install.sh
# Keeps an installed torch (CPU or CUDA); otherwise installs the CPU wheel torch==2.13.0. pip never
# chooses a torch by itself (that would be a multi-GB CUDA build), and the extension is built against
# the installed torch (--no-build-isolation).
set -euo pipefail
cd "$(dirname "$0")/.."

sudo=""
[ "$(id -u)" = 0 ] || sudo="sudo"
# open3d's wheel needs libusb-1.0 and libgomp at import time; the studio's browser test drives Debian's
# chromium (Playwright cannot download its own browser here).
if ! ldconfig -p | grep -q "libusb-1.0.so.0" || ! ldconfig -p | grep -q "libgomp.so.1" || ! [ -x /usr/bin/chromium ]; then
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq libusb-1.0-0 libgomp1 chromium
fi

if ! python -c "import torch" 2>/dev/null; then
  python -m pip install -q "torch==2.13.0"
fi
python -m pip install -q --no-build-isolation -e ".[test]"
python -c "import torchlight, torch; print('torchlight', torchlight.__version__, 'with torch', torch.__version__)"
