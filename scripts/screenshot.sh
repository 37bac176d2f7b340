#!/usr/bin/env bash
# Screenshot of a blastwave recording as the real viewer shows it, without a display.
#
#   scripts/screenshot.sh REC.rrd OUT.png [WAIT_SECONDS [LAYOUT.rbl]]
#
# Starts the pip viewer (`pip install rerun-sdk==0.36.3`; software Vulkan from Debian's
# `mesa-vulkan-drivers`) headless on 127.0.0.1 at a free port, waits for the start-up
# notifications to fade, asks it for a 1280x800 screenshot and stops it: no viewer process is
# left running, whatever happens (the trap stops its process group).
# The layout is the one stored in the recording (or LAYOUT.rbl); it follows the newest data, so the picture is
# the recording's last step (record a shorter run with --max-steps for an earlier step).
set -euo pipefail

rrd=$(realpath "$1")
out=$(realpath -m "$2")
wait_s=${3:-12}
layout=()
[ -n "${4:-}" ] && layout=("$(realpath "$4")")
port=${SCREENSHOT_PORT:-$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}

command -v rerun >/dev/null || { echo "screenshot: no rerun viewer on the PATH (pip install rerun-sdk==0.36.3)" >&2; exit 2; }
log=$(mktemp)
# In a session of its own: `rerun` may be a wrapper (pip, pyenv) that starts the viewer as a
# child, so the whole process group is stopped, not only the process started here.
setsid rerun --headless --bind 127.0.0.1 --port "$port" "$rrd" "${layout[@]}" --window-size 1280x800 >"$log" 2>&1 &
viewer=$!
cleanup() {
    kill -TERM -- "-$viewer" 2>/dev/null || true
    wait "$viewer" 2>/dev/null || true
    rm -f "$log"
}
trap cleanup EXIT

sleep "$wait_s"
if ! kill -0 "$viewer" 2>/dev/null; then
    echo "screenshot: the viewer exited:" >&2
    tail -5 "$log" >&2
    # without a GPU the viewer renders through software Vulkan (lavapipe), which a new machine lacks
    if grep -q "Failed to get render context" "$log"; then
        echo "screenshot: no renderer: install software Vulkan (apt-get install mesa-vulkan-drivers)" >&2
    fi
    exit 1
fi
rm -f "$out"
python3 - "$port" "$out" <<'PY'
import sys, time, os
from rerun.experimental import ViewerClient
port, out = sys.argv[1], sys.argv[2]
ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy").save_screenshot(out)
for _ in range(100):  # the viewer writes the file on its side
    if os.path.exists(out) and os.path.getsize(out) > 0:
        break
    time.sleep(0.1)
else:
    sys.exit(f"screenshot: {out} was not written")
PY
echo "screenshot: $out"
