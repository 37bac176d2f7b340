#!/usr/bin/env bash
# Are two builds the same bits? Runs the cases below with each binary and compares their final
# snapshots byte for byte: the check every "snapshots byte-identical" in the README's
# performance sections stands on (an optimisation that keeps the arithmetic must pass it).
#
#   scripts/bitcheck.sh OLD_BINARY NEW_BINARY [WORKDIR]
#
# Twelve cases (the three searches on the sedov-3d lattice, sedov-2d free and periodic with the
# three searches, sod-1d, cloud-3d, asymmetric-2d, gas-ball-2d, sedov-3d-glass), each at 1 and 2
# threads: 24 comparisons, about a minute with release builds on 2 cores. Prints each case
# that differs or fails, then "same S diff D"; exits 1 if any differs or fails.
set -uo pipefail

old=$1
new=$2
dir=${3:-$(mktemp -d)}
mkdir -p "$dir"
cases=(
  "sedov3-tree|sedov-3d --particles 5832 --t-end 0.02 --neighbours kdtree"
  "sedov3-brute|sedov-3d --particles 5832 --t-end 0.02 --neighbours brute"
  "sedov3-cells|sedov-3d --particles 5832 --t-end 0.02 --neighbours cells"
  "sedov2-free|sedov-2d --particles 4096 --t-end 0.02"
  "sedov2-per|sedov-2d --particles 4096 --t-end 0.02 --set boundary.kind=periodic"
  "sedov2-per-cells|sedov-2d --particles 4096 --t-end 0.02 --set boundary.kind=periodic --neighbours cells"
  "sedov2-per-brute|sedov-2d --particles 2048 --t-end 0.02 --set boundary.kind=periodic --neighbours brute"
  "sod|sod-1d --t-end 0.05"
  "cloud3|cloud-3d --particles 6000 --max-steps 15"
  "asym2|asymmetric-2d --max-steps 60"
  "ball2|gas-ball-2d --particles 3000 --max-steps 40"
  "glass|sedov-3d-glass --t-end 0.01"
)
same=0
diff=0
for c in "${cases[@]}"; do
  name=${c%%|*}
  read -r -a args <<< "${c#*|}"
  for t in 1 2; do
    ok=1
    for side in old new; do
      bin=$old
      [ "$side" = new ] && bin=$new
      if ! "$bin" run "${args[@]}" --headless --quiet --threads "$t" \
        --snapshot "$dir/$name-$t-$side.csv" > /dev/null 2> "$dir/$name-$t-$side.err"; then
        echo "FAILED ($side binary): $name, $t threads (see $dir/$name-$t-$side.err)"
        ok=0
      fi
    done
    if [ $ok = 1 ] && [ -s "$dir/$name-$t-new.csv" ] && cmp -s "$dir/$name-$t-old.csv" "$dir/$name-$t-new.csv"; then
      same=$((same + 1))
    else
      diff=$((diff + 1))
      echo "DIFFERS: $name, $t threads"
    fi
  done
done
echo "same $same diff $diff"
[ $diff = 0 ]
