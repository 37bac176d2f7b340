#!/usr/bin/env bash
# The browser viewer, checked in a real browser: builds blastwave with the `web_viewer` feature,
# serves a short run (`--serve`, on 127.0.0.1), opens the page in headless Chromium (Debian's
# `chromium` package, software WebGL, driven by Playwright from npm), takes a screenshot and
# fails unless particles show on it.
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

# Playwright (the npm package playwright-core, installed once under $cache; it drives Debian's
# Chromium and downloads no browser) loads the page and waits in real time: the viewer is a
# WebAssembly bundle that compiles, connects to the gRPC server and draws.
cache=${WEB_CHECK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/blastwave-web-check}
if [ ! -d "$cache/node_modules/playwright-core" ]; then
    command -v npm >/dev/null || { echo "web-viewer-check: needs npm for playwright-core" >&2; exit 2; }
    mkdir -p "$cache"
    npm install --silent --no-audit --no-fund --prefix "$cache" playwright-core@1 >&2
fi
# The flags keep Chromium from reaching out of this machine; WebGL is software (SwiftShader).
NODE_PATH="$cache/node_modules" node - "$url" "$out" "${WEB_CHECK_WAIT_MS:-25000}" <<'JS'
const { chromium } = require("playwright-core");
const [url, out, waitMs] = process.argv.slice(2);
(async () => {
  const browser = await chromium.launch({
    executablePath: "/usr/bin/chromium",
    args: ["--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync",
           "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
  });
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.goto(url, { waitUntil: "load", timeout: 60000 });
  await page.waitForTimeout(Number(waitMs));
  await page.screenshot({ path: out });
  await browser.close();
})().catch((e) => { console.error(`web-viewer-check: ${e}`); process.exit(1); });
JS
[ -s "$out" ] || { echo "web-viewer-check: no screenshot" >&2; exit 1; }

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
for r, g, b in img.get_flattened_data() if hasattr(img, 'get_flattened_data') else img.getdata():
    if max(r, g, b) - min(r, g, b) < 60:
        continue
    if any(abs(r - a) + abs(g - c) + abs(b - d) < 45 for a, c, d in anchors):
        hits += 1
need = 1500
print(f"web-viewer-check: {hits} particle-coloured pixels in {sys.argv[1]} (need {need})", file=sys.stderr)
sys.exit(0 if hits >= need else 1)
PY
