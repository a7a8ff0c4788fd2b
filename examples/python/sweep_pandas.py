"""A small sweep into pandas: the optimal wavenumber of the periodic crawler over the number
of segments N and the cost weight w (a corner of Figure 10), then a pivot table of it.

    python examples/python/sweep_pandas.py [OUT.csv]

The grid is a dict in the shape of a sweep file; `peristalsis.sweep` returns a DataFrame
with the columns and numbers of `peristalsis sweep`'s sweep.csv.
"""

import sys

import peristalsis

grid = {
    "command": "gait",
    "periodic": True,
    "length": 1.0,
    "p": 100,
    "grid": {
        "segments": {"range": [3, 30]},
        "w": [0.0, {"logspace": [1e-2, 10.0, 4]}],
    },
}
df = peristalsis.sweep(grid)
table = df.pivot(index="segments", columns="w", values="wavenumber")
print(f"{len(df)} points, columns: {', '.join(df.columns[:6])}, ...")
print(table.tail(5).to_string())
if len(sys.argv) > 1:
    df.to_csv(sys.argv[1], index=False)
    print(f"-> {sys.argv[1]}")
