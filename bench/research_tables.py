#!/usr/bin/env python3
"""The table of bench/research_data.sh: one row per data mix, the rate and
PA-MPJPE per held-out subject (all its test poses, noiseless), the mean over
categories (as plcr eval's Table 2) and the mean rate at each noise level.
Usage: bench/research_tables.py NAME... (NAME as in bench/results/research_NAME.json)."""
import json, sys

rows = []
for name in sys.argv[1:]:
    j = json.load(open(f"bench/results/research_{name}.json"))
    method = j["protocol"]["default_method"] if j["protocol"]["default_method"] in j["methods"] else next(iter(j["methods"]))
    rounds = [r["name"] for r in j["protocol"]["rounds"]]
    per_round = {r: [0, 0.0, 0.0] for r in rounds}  # poses, rate * poses, mm * poses
    for cell, f in zip(j["protocol"]["cells"], j["rounds"][method]):
        acc = per_round[rounds[cell["round"]]]
        acc[0] += f["poses"]
        acc[1] += f["rec_rate"] * f["poses"]
        acc[2] += f["pa_mpjpe_mm"] * f["poses"]
    mean = j["methods"][method]["all"]
    noise = j["noise"][method]
    rows.append((name, per_round, mean, noise, j["protocol"]["wall_seconds"]))
subjects = list(rows[0][1])
levels = list(rows[0][3])
print("| data | " + " | ".join(subjects) + " | mean of categories | " + " | ".join(f"k={k}" for k in levels) + " | s |")
print("|---|" + "---|" * (len(subjects) + len(levels) + 2))
for name, per_round, mean, noise, seconds in rows:
    cells = [f"{100 * a[1] / a[0]:.1f}% / {a[2] / a[0]:.0f}" for a in per_round.values()]
    cells.append(f"{100 * mean['rec_rate']:.1f}% / {mean['pa_mpjpe_mm']:.1f}")
    cells += [f"{100 * noise[k]['rec_rate']:.1f}%" for k in levels]
    print(f"| {name} | " + " | ".join(cells) + f" | {seconds:.0f} |")
