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
# The build (about 3 minutes on two cores) is skipped when this checkout is already installed, editable,
# from the same sources (setup.py, with its dependencies, and csrc/) against the same torch and Python:
# CI runs this script twice (its own install, then the README's test command), and a second build of
# unchanged sources would only cost time.
stamp="build/install-stamp"
sources="$( (python -c 'import sys, torch; print(sys.executable, torch.__version__, torch.version.cuda)' &&
             cat setup.py && find csrc -type f | LC_ALL=C sort | xargs cat) | sha256sum | cut -d' ' -f1)"
# (Checked from another folder, so that Python finds the installed torchlight, not this one.)
here="$PWD"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$sources" ] && (cd / && python - "$here" <<'CHECK') 2>/dev/null
import os, sys
import torchlight, torchlight.ops  # noqa: F401  (the op library, built and loaded after torch; the stamp covers setup.py's packages)
here = os.path.realpath(sys.argv[1])
sys.exit(0 if os.path.realpath(torchlight.__file__).startswith(here + os.sep) else 1)
CHECK
then
  echo "install: torchlight is installed from these sources already (build skipped; rm $stamp to force it)"
else
  rm -f "$stamp"
  python -m pip install -q --no-build-isolation -e ".[test,docs]"
  mkdir -p build && echo "$sources" > "$stamp"
fi
# An editable install leaves the package's modules uncompiled, and where PYTHONDONTWRITEBYTECODE is set
# (as on CI machines) Python never writes their bytecode: every command would compile them again (about
# 0.13 s of each start-up). compileall writes it regardless, and skips what is up to date.
python -m compileall -q torchlight
python -c "import torchlight, torch; print('torchlight', torchlight.__version__, 'with torch', torch.__version__)"
