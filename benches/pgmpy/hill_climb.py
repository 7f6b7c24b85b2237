#!/usr/bin/env python3
"""pgmpy's HillClimbSearch on a CSV of discrete samples: the baseline for glance's
structure learning (issue 6 figures).

    python3 benches/pgmpy/hill_climb.py alarm-5000.csv [--out result.json]

Prints (and writes as JSON) the BIC of the learned DAG (natural log, the same convention as
`glance bn learn`), the arcs and the wall time of the search. pgmpy's defaults are used:
empty start graph, tabu length 100, epsilon 1e-4, no in-degree limit.
"""
import argparse
import json
import time
import warnings

warnings.filterwarnings("ignore", category=FutureWarning)

import pandas as pd
from pgmpy.estimators import HillClimbSearch

try:  # pgmpy >= 1.0
    from pgmpy.estimators import BIC as BicScore
except ImportError:  # older pgmpy
    from pgmpy.estimators import BicScore


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv")
    ap.add_argument("--out")
    args = ap.parse_args()
    data = pd.read_csv(args.csv, dtype=str)
    score = BicScore(data)
    t0 = time.perf_counter()
    dag = HillClimbSearch(data).estimate(scoring_method=score, show_progress=False)
    seconds = time.perf_counter() - t0
    # Score every node, including isolated ones (dag.nodes may omit them).
    parents = {v: sorted(dag.get_parents(v)) if v in dag.nodes else [] for v in data.columns}
    bic = sum(score.local_score(v, parents[v]) for v in data.columns)
    result = {
        "rows": len(data),
        "variables": len(data.columns),
        "bic": bic,
        "arcs": sorted([p, v] for v in parents for p in parents[v]),
        "seconds": seconds,
    }
    print(json.dumps({k: result[k] for k in ("rows", "variables", "bic", "seconds")}))
    print(f"{len(result['arcs'])} arcs")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
