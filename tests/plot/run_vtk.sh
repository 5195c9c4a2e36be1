#!/usr/bin/env bash
# Run the VTK test under a virtual X server: VTK's Debian build renders
# through GLX, so an offscreen render window still needs a display.
set -euo pipefail
py=$1; shift
if ! command -v xvfb-run >/dev/null; then
  echo "plot.vtk: xvfb-run not found: install the Debian packages xvfb and xauth (bash scripts/setup.sh does)" >&2
  exit 1
fi
exec xvfb-run -a -s "-screen 0 1024x768x24" "$py" "$@"
