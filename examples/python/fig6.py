"""Figure 6 of the paper from Python: the moduli and phases of the optimal gait of a 15-segment
crawler (p = 100, w = 1), their identical-phase-difference (IPD) approximation, and its
relative error.

    python examples/python/fig6.py [OUT.png]

Computes the scenario configs/fig6_gait_n15.toml (the same numbers as
`peristalsis run configs/fig6_gait_n15.toml`) and draws it with matplotlib (Agg backend).
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import peristalsis

out = Path(sys.argv[1] if len(sys.argv) > 1 else "fig6_gait_n15.png")
config = Path(__file__).resolve().parents[2] / "configs" / "fig6_gait_n15.toml"
g = peristalsis.run(config)
assert isinstance(g, peristalsis.GaitResult)  # the scenario is a gait

n = np.arange(1, g.segments + 1)
# phases unwrapped along the body: ϑ_1, then ϑ_1 + the (wrapped) steps
unwrapped = g.phases[0] + np.concatenate([[0.0], np.cumsum(g.phase_steps)])
ipd = g.ipd

fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 5.6), constrained_layout=True)
fig.suptitle(f"Figure 6: optimal gait, N = {g.segments}, p = {g.p:g}, w = {g.w:g} (A = 0, B = G)")
a.plot(n, g.moduli, "o-", label="optimal gait")
a.axhline(ipd.rho, color="C1", label="IPD mean of ρ_n")
a.set(title="(A) moduli ρ_n", xlabel="segment n", ylabel="ρ_n")
a.legend(loc="lower center")
b.plot(n, unwrapped, "o", label="optimal gait")
b.plot(n, n * ipd.step + ipd.theta0, "-", label="IPD fit nϑ* + ϑ₀")
b.set(title="(B) phases ϑ_n", xlabel="segment n", ylabel="ϑ_n (rad)")
b.legend(loc="upper left")
c.plot(n, ipd.relative_errors, "o-", color="C3")
c.set(title="(C) relative error of the IPD model", xlabel="segment n",
      ylabel="|ε_n − ε_n^IPD| / ρ_n", ylim=(0, ipd.max_relative_error * 1.15))
fig.savefig(out, dpi=100)
print(f"eigenvalue {g.eigenvalue:.6g}, IPD step ϑ* = {ipd.step:.6g} rad, "
      f"max relative error {ipd.max_relative_error:.3g} -> {out}")
