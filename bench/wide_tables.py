#!/usr/bin/env python3
"""Side-by-side tables of bench/wide_eval.sh's results: one row per category
(and the mean of categories), one column pair (rec_rate %, PA-MPJPE mm) per
evaluation and method. Usage: bench/wide_tables.py NAME[:METHOD]... (NAME as in
bench/results/wide_NAME.json; METHOD defaults to every method of the file)."""
import json, sys

columns = []
for arg in sys.argv[1:]:
    name, _, method = arg.partition(":")
    j = json.load(open(f"bench/results/wide_{name}.json"))
    for m in [method] if method else list(j["methods"]):
        columns.append((f"{name} `{m}`", j["methods"][m], j["protocol"]["categories"]))
rows = []
for _, _, cats in columns:
    rows += [c for c in cats if c not in rows]
rows.append("all")
print("| category | " + " | ".join(c[0] for c in columns) + " |")
print("|---|" + "---|" * len(columns))
for r in rows:
    cells = []
    for _, figures, _ in columns:
        f = figures.get(r)
        cells.append("" if not f or f["poses"] == 0 else f"{100 * f['rec_rate']:.1f}% / {f['pa_mpjpe_mm']:.0f}")
    print(f"| {'**mean**' if r == 'all' else r} | " + " | ".join(cells) + " |")
