"""Figures of the tensile-instability study: measured growth rate against the linear theory,
against the pressure P = rho^2 (rho - rho0) of the cubic fluid (tension P < 0 on the left).

    PY=$(bash validation/setup.sh | tail -1)
    $PY papers/studies/tensile/plot.py        # reads chain/ and lattice/results.json, writes growth.png
"""
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def runs(folder):
    with open(os.path.join(HERE, folder, "results.json")) as f:
        return json.load(f)["runs"]


def pressure(run):
    rho = run["metrics"]["lattice_density"]
    return rho * rho * (rho - run["values"]["rho0"])


def panel(ax, folder, groups, title):
    data = runs(folder)
    for (key, colour, name) in groups:
        chosen = sorted((r for r in data if all(r["values"].get(k) == v for k, v in key.items())), key=pressure)
        p = [pressure(r) for r in chosen]
        ax.plot(p, [r["metrics"]["lattice_growth"] for r in chosen], "-", color=colour, label=f"{name}: linear theory")
        measured = [(pressure(r), r["metrics"]["probe_rate"]) for r in chosen if "probe_rate" in r["metrics"]]
        stable = [pressure(r) for r in chosen if "probe_rate" not in r["metrics"]]
        if measured:
            ax.plot(*zip(*measured), "o", color=colour, label=f"{name}: measured")
        if stable:
            ax.plot(stable, [0.0] * len(stable), "x", color=colour, ms=8)
    ax.axvline(0.0, color="grey", lw=0.8)
    ax.set_xlabel("P = rho^2 (rho - rho0)   (tension < 0 < compression)")
    ax.set_ylabel("growth rate of the perturbation")
    ax.set_title(title)
    ax.legend(fontsize=8)


fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
panel(
    axes[0],
    "chain",
    [
        ({"h": 2.5, "core": "none"}, "C0", "h = 2.5a"),
        ({"h": 4, "core": "none"}, "C1", "h = 4a"),
        ({"h": 2.5, "core": "core"}, "C2", "h = 2.5a, core"),
        ({"h": 4, "core": "core"}, "C3", "h = 4a, core"),
    ],
    "chain of 64 (x: measured stable)",
)
panel(
    axes[1],
    "lattice",
    [({"core": "none"}, "C0", "no core"), ({"core": "core"}, "C2", "core eps 0.05, sigma 1.3")],
    "16 x 16 triangular lattice, h = 3",
)
fig.tight_layout()
fig.savefig(os.path.join(HERE, "growth.png"), dpi=110)
print("wrote", os.path.join(HERE, "growth.png"))
