#!/usr/bin/env bash
# Regenerates the screenshots under docs/shots/ from the real viewer (see scripts/screenshot.sh):
# for each scene (and the comparisons of asymmetric clouds, one a --vary sweep) a recording that ends at the
# first step, at half the end time and at the end, each shown as the viewer opens it (following
# the newest data, so at that step), reduced to 256 colours to keep the files small.
#
#   scripts/docs-screenshots.sh            (needs rerun-sdk==0.36.3, mesa-vulkan-drivers, imagemagick)
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
shots="$here/docs/shots"
mkdir -p "$shots"
# BLASTWAVE=path/to/blastwave uses that binary instead of building the release one.
bin=${BLASTWAVE:-}
if [ -z "$bin" ]; then
    cargo build --quiet --release --manifest-path "$here/Cargo.toml" --bin blastwave
    bin="${CARGO_TARGET_DIR:-$here/target}/release/blastwave"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# name | blastwave arguments | end time | which steps
runs=(
    "asymmetric-2d|run asymmetric-2d|1.2|first middle last"
    "gas-ball-2d|run gas-ball-2d|1.0|first middle last"
    "cloud-3d|run cloud-3d|1.0|first middle last"
    "sedov-3d|run sedov-3d|0.1|first middle last"
    "compare-asymmetric|compare asymmetric-2d $here/docs/scenes/asymmetric-2d-heavy-knot.toml|1.2|first middle last"
    "sod-1d|run sod-1d|0.2|last"
    "compare-square-asymmetric|compare square-2d asymmetric-2d|1.2|last"
    "sweep-knot-density|compare asymmetric-2d --vary region.1.density=2,4,8|1.2|last"
)
only=${SHOTS_ONLY:-}
for entry in "${runs[@]}"; do
    IFS='|' read -r name args t_end whens <<<"$entry"
    [ -n "$only" ] && [[ " $only " != *" $name "* ]] && continue
    for when in $whens; do
        case $when in
            first) extra=(--max-steps 0) ;;
            middle) extra=(--t-end "$(python3 -c "print($t_end / 2)")") ;;
            last) extra=() ;;
        esac
        # shellcheck disable=SC2086
        "$bin" $args "${extra[@]}" --quiet --save "$work/$name.rrd"
        "$here/scripts/screenshot.sh" "$work/$name.rrd" "$work/$name.png" 10 >/dev/null
        convert "$work/$name.png" -colors 256 "PNG8:$shots/$name-$when.png"
        echo "docs-screenshots: $shots/$name-$when.png"
    done
done
