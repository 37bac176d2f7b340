#!/usr/bin/env python3
"""Load balance and traffic of a distributed run against the rank count (README, "Running on a
cluster"): runs sedov-3d and cloud-3d under `mpirun -n R` for R = 1..4 with a binary built with
`--features mpi`, reads the lead's end-of-run line ("R ranks: P passes cut by active particles
(busiest rank X the mean), M MB received by the lead (I items a pass), S s of its time in the
exchange ...; each rank's own share of the passes took A / B / ... s (busiest Y x the mean;
pass by pass the slowest Z x)")
and the job's CPU and wall time, and writes docs/mpi-balance.csv and docs/mpi-balance.svg (no
plotting library needed).

    cargo build --release --no-default-features --features mpi
    python3 docs/mpi_balance.py target/release/blastwave
    python3 docs/mpi_balance.py --plot      # redraw the figure from the csv

The balance by active particles and the bytes are counts, the same on any machine; the times
(and the balance in time, `time_balance`) are this machine's, and above 2 ranks on 2 cores
they are oversubscribed: a rank's share then includes the time it waited for a core.
"""
import csv
import os
import re
import resource
import subprocess
import sys
import time

CASES = {
    "sedov-3d": ["run", "sedov-3d", "--headless", "--threads", "1", "--t-end", "0.05"],
    "cloud-3d": ["run", "cloud-3d", "--headless", "--threads", "1", "--max-steps", "20"],
}
RANKS = [1, 2, 3, 4]
LINE = re.compile(
    r"(\d+) ranks: (\d+) passes cut by active particles \(busiest rank ([0-9.]+)x the mean\), ([0-9.]+) MB "
    r"received by the lead \(([0-9.]+) items a pass\), ([0-9.]+) s of its time in the exchange.*?"
    r"own share of the passes took ([0-9. /]+) s \(busiest ([0-9.]+)x the mean; pass by pass the slowest ([0-9.]+)x\)"
)


def run(exe, ranks, args):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", CI="1")
    cmd = ["mpirun", "--oversubscribe", "-n", str(ranks), exe] + args
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    m = LINE.search(out.stderr)
    if ranks > 1 and not m:
        sys.exit(f"{' '.join(cmd)}: no ranks line in:\n{out.stderr}")
    if not m:
        return dict(cpu_s=round(cpu, 2), wall_s=round(wall, 2), passes=0, balance=1.0, mb=0.0, items=0.0,
                    exchange_s=0.0, busy_s="", time_balance=1.0, pass_balance=1.0)
    return dict(cpu_s=round(cpu, 2), wall_s=round(wall, 2), passes=int(m.group(2)), balance=float(m.group(3)),
                mb=float(m.group(4)), items=float(m.group(5)), exchange_s=float(m.group(6)),
                busy_s=m.group(7).strip().replace(" / ", ";"), time_balance=float(m.group(8)),
                pass_balance=float(m.group(9)))


def svg(rows, path):
    """Three panels against R: the busiest rank over the mean (solid: by active particles;
    dashed: the slowest rank's seconds in its share over the mean's, pass by pass, up to 2 ranks,
    one core each), MB received by the
    lead, and the items (particles' results, pairs, lists) it receives a pass: the volume a halo
    would carry."""
    w, h, pad = 1000, 300, 60
    colours = {"sedov-3d": "#d62728", "cloud-3d": "#1f77b4"}
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
             f'<rect width="{w}" height="{h}" fill="white"/>']
    panels = [("busiest rank / mean", "balance", 1.0), ("MB received by the lead", "mb", 0.0),
              ("items received a pass", "items", 0.0)]
    pw = (w - (len(panels) + 1) * pad) / len(panels)
    for k, (title, key, floor) in enumerate(panels):
        x0 = pad + k * (pw + pad)
        y0, y1 = h - pad, pad
        top = max(r[key] for r in rows) * 1.1 or 1.0
        lo = floor if key == "balance" else 0.0
        if key == "balance":
            top = max(top, 1.1)
        sx = lambda r: x0 + (r - RANKS[0]) / (RANKS[-1] - RANKS[0]) * pw
        sy = lambda v: y0 - (v - lo) / (top - lo) * (y0 - y1)
        parts.append(f'<line x1="{x0}" y1="{y0}" x2="{x0 + pw}" y2="{y0}" stroke="black"/>')
        parts.append(f'<line x1="{x0}" y1="{y0}" x2="{x0}" y2="{y1}" stroke="black"/>')
        parts.append(f'<text x="{x0 + pw / 2}" y="{y1 - 15}" text-anchor="middle">{title}</text>')
        for r in RANKS:
            parts.append(f'<text x="{sx(r)}" y="{y0 + 16}" text-anchor="middle">{r}</text>')
        parts.append(f'<text x="{x0 + pw / 2}" y="{y0 + 34}" text-anchor="middle">ranks</text>')
        for t in range(5):
            v = lo + (top - lo) * t / 4
            label = f"{v:,.0f}" if top > 100 else f"{v:.3g}"
            parts.append(f'<text x="{x0 - 6}" y="{sy(v) + 4}" text-anchor="end">{label}</text>')
        for case, colour in colours.items():
            pts = [(sx(r["ranks"]), sy(r[key])) for r in rows if r["case"] == case]
            parts.append('<polyline fill="none" stroke="{}" stroke-width="2" points="{}"/>'.format(
                colour, " ".join(f"{x:.1f},{y:.1f}" for x, y in pts)))
            if key == "balance":  # pass by pass in time, dashed (up to 2 ranks: one core each)
                tp = [(sx(r["ranks"]), sy(min(r["pass_balance"], top))) for r in rows
                      if r["case"] == case and r["ranks"] <= 2]
                parts.append('<polyline fill="none" stroke="{}" stroke-width="2" stroke-dasharray="5,4" points="{}"/>'
                             .format(colour, " ".join(f"{x:.1f},{y:.1f}" for x, y in tp)))
            for x, y in pts:
                parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3" fill="{colour}"/>')
    for i, (case, colour) in enumerate(colours.items()):
        parts.append(f'<text x="{pad + 20}" y="{pad + 20 + 16 * i}" fill="{colour}">{case}</text>')
    parts.append(f'<text x="{pad + 20}" y="{pad + 52}">solid: active particles; dashed: seconds,</text>')
    parts.append(f'<text x="{pad + 20}" y="{pad + 66}">pass by pass (to 2 ranks: a core each)</text>')
    parts.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    exe = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    if exe == "--plot":  # redraw the figure from docs/mpi-balance.csv
        with open(os.path.join(here, "mpi-balance.csv")) as f:
            rows = [{k: (v if k in ("case", "busy_s") else float(v)) for k, v in r.items()} for r in csv.DictReader(f)]
        svg(rows, os.path.join(here, "mpi-balance.svg"))
        return
    rows = []
    for case, args in CASES.items():
        for ranks in RANKS:
            rows.append(dict(case=case, ranks=ranks, **run(exe, ranks, args)))
            print(rows[-1], flush=True)
    with open(os.path.join(here, "mpi-balance.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    svg(rows, os.path.join(here, "mpi-balance.svg"))


if __name__ == "__main__":
    main()
