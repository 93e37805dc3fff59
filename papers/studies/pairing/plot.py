"""Figure of the pairing study: the paired fraction against h/spacing, one curve per
temperature, one panel per core; the dashed line is an ideal gas's (Poisson) fraction
1 - exp(-pi n d^2) at n = 1, d = 0.5.

    PY=$(bash validation/setup.sh | tail -1)
    $PY papers/studies/pairing/plot.py        # reads results.json, writes pairing.png
"""
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(HERE, "results.json")) as f:
    data = json.load(f)["runs"]

cores = list(dict.fromkeys(r["values"]["core"] for r in data))
temperatures = sorted({r["values"]["temperature"] for r in data})
poisson = 1.0 - math.exp(-math.pi * 0.25)
fig, axes = plt.subplots(1, len(cores), figsize=(5 * len(cores), 4.4), sharey=True)
for ax, core in zip(axes, cores):
    for k, t in enumerate(temperatures):
        chosen = sorted((r for r in data if r["values"]["core"] == core and r["values"]["temperature"] == t),
                        key=lambda r: r["values"]["h"])
        ax.plot([r["values"]["h"] for r in chosen], [r["metrics"].get("paired_fraction", float("nan")) for r in chosen],
                "o-", color=f"C{k}", label=f"kT = {t:g}")
    ax.axhline(poisson, color="grey", ls="--", lw=1, label="ideal gas (Poisson)")
    ax.set_title(f"core: {core}")
    ax.set_xlabel("h / spacing")
    ax.legend(fontsize=8)
axes[0].set_ylabel("paired fraction (nearest neighbour < 0.5 spacing)")
fig.tight_layout()
fig.savefig(os.path.join(HERE, "pairing.png"), dpi=110)
print("wrote", os.path.join(HERE, "pairing.png"))
