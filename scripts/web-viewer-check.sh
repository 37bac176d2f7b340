#!/usr/bin/env bash
# The browser viewer, checked in a real browser: builds blastwave with the `web_viewer` feature,
# serves a short run (`--serve`, on 127.0.0.1), opens the page in headless Chromium (Debian's
# `chromium` package, software WebGL), takes a screenshot and fails unless particles show on it.
#
#   scripts/web-viewer-check.sh [OUT.png]        (default: web-viewer.png)
#
# Exit 0: the page shows the particles; 1: it does not (the screenshot says what it shows
# instead); 2: a tool is missing. Every process it starts is stopped on the way out.
set -euo pipefail

out=$(realpath -m "${1:-web-viewer.png}")
here=$(cd "$(dirname "$0")/.." && pwd)
scene=${WEB_CHECK_SCENE:-gas-ball-2d}
command -v chromium >/dev/null || { echo "web-viewer-check: no chromium (apt-get install chromium)" >&2; exit 2; }
python3 -c 'import PIL' 2>/dev/null || { echo "web-viewer-check: Python needs Pillow (pip install pillow)" >&2; exit 2; }

echo "web-viewer-check: building with --features web_viewer" >&2
cargo build --quiet --manifest-path "$here/Cargo.toml" --features web_viewer --bin blastwave
target=${CARGO_TARGET_DIR:-$here/target}
bin="$target/debug/blastwave"

work=$(mktemp -d)
server=""
cleanup() {
    if [ -n "$server" ]; then
        # Ctrl-C first (closes the recording), then make sure.
        kill -INT -- "-$server" 2>/dev/null || true
        sleep 1
        kill -KILL -- "-$server" 2>/dev/null || true
        wait "$server" 2>/dev/null || true
    fi
    rm -rf "$work"
}
trap cleanup EXIT

# Its own process group, so that the cleanup reaches everything it starts.
setsid "$bin" run "$scene" --serve --max-steps 20 --quiet 2>"$work/serve.log" &
server=$!
url=""
for _ in $(seq 1 100); do
    url=$(sed -n 's/^serving the web viewer at //p' "$work/serve.log" | head -1)
    [ -n "$url" ] && break
    kill -0 "$server" 2>/dev/null || { cat "$work/serve.log" >&2; exit 1; }
    sleep 0.2
done
[ -n "$url" ] || { echo "web-viewer-check: the server printed no URL" >&2; cat "$work/serve.log" >&2; exit 1; }
echo "web-viewer-check: $url" >&2

# The flags that keep Chromium from reaching out of this machine, and software WebGL. The
# virtual time budget lets the page load the viewer, connect and draw before the picture.
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$work/profile" --use-angle=swiftshader --enable-unsafe-swiftshader \
    --window-size=1280,800 --virtual-time-budget="${WEB_CHECK_BUDGET_MS:-40000}" \
    --screenshot="$out" "$url" >"$work/chromium.log" 2>&1 || true
[ -s "$out" ] || { echo "web-viewer-check: no screenshot" >&2; tail -5 "$work/chromium.log" >&2; exit 1; }

# Particles are drawn in viridis colours; the viewer's own interface is grey with a few blue
# accents. Count the pixels close to a viridis colour from its green-to-yellow half (which
# nothing in the interface uses).
python3 - "$out" <<'PY'
import sys
from PIL import Image
# Viridis from t = 0.35 to 1 (van der Walt & Smith 2015), a few anchors.
anchors = [(38, 130, 142), (31, 150, 139), (32, 168, 132), (53, 183, 121), (94, 201, 98),
           (144, 215, 67), (196, 225, 39), (253, 231, 37)]
img = Image.open(sys.argv[1]).convert("RGB")
hits = 0
for r, g, b in img.getdata():
    if max(r, g, b) - min(r, g, b) < 60:
        continue
    if any(abs(r - a) + abs(g - c) + abs(b - d) < 45 for a, c, d in anchors):
        hits += 1
need = 1500
print(f"web-viewer-check: {hits} particle-coloured pixels in {sys.argv[1]} (need {need})", file=sys.stderr)
sys.exit(0 if hits >= need else 1)
PY
