#!/usr/bin/env python3
"""The training-set cost J of the explicit controllers for one setting of study options.

Runs `empc study --robustness` on each training scenario (steps, mismatch, idle, random,
setpoints; never the WHTC) and prints, per robustness case and scheme, the mean J of
tools/sim/tuning_cost.hpp over the scenarios, the smoke seconds, the travel per second and the
largest oscillation after settling. How the measurement filter's default was chosen
(docs/tuning.md, "The measurement filter"):

    scripts/training-set-cost.py --empc build/tools/empc --grid G --blob B -- --filter-tau 0.1
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

SCENARIOS = ["steps", "mismatch", "idle", "random", "setpoints"]


def cost(m):
    """J of one run: the scales of tools/sim/tuning_cost.hpp."""
    s = m["seconds"]
    return (m["e_p_im_bar"] / 0.05 + m["e_x_egr"] / 0.01 +
            (m["travel_egr_pct"] + m["travel_vgt_pct"]) / s / 10 + m["smoke_s"] / s / 0.01)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--empc", default="build/tools/empc")
    ap.add_argument("--grid", required=True)
    ap.add_argument("--blob", required=True)
    ap.add_argument("study_options", nargs="*", help="after --: passed to every empc study")
    a = ap.parse_args()
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for sc in SCENARIOS:
            out = os.path.join(tmp, sc)
            cmd = [a.empc, "study", "--scenario", sc, "--grid", a.grid, "--blob", a.blob,
                   "--impl", "explicit", "--robustness", "--no-plot", "--quiet", "--json",
                   "-o", out] + a.study_options
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"{' '.join(cmd)} failed:\n{r.stderr}")
            for case in json.loads(r.stdout)["robustness"]:
                for m in case["schemes"]:
                    runs.setdefault((case["case"], m["scheme"]), []).append(m)
    print("case | scheme | J | smoke [s] | travel [%/s] | osc. after settling [%]")
    for (case, scheme), ms in runs.items():
        seconds = sum(m["seconds"] for m in ms)
        travel = sum(m["travel_egr_pct"] + m["travel_vgt_pct"] for m in ms) / seconds
        osc = max(max(m["osc_egr_pct"] or 0, m["osc_vgt_pct"] or 0) for m in ms)
        print(f"{case} | {scheme} | {sum(cost(m) for m in ms) / len(ms):.3f} | "
              f"{sum(m['smoke_s'] for m in ms):.1f} | {travel:.1f} | {osc:.2f}")


if __name__ == "__main__":
    main()
