"""The three-codes study's headline on a small grid (issue 13): the Lucy fluid run by isomorph's
MD engine, its SPAM engine and LAMMPS (pair_style table at N points), velocity Verlet.

- MD and SPAM are the same map: their final positions agree to rounding (in fact bit for bit);
- every code's trajectory error against the RK4 reference falls as dt^2 (order 2 +- 0.3);
- LAMMPS differs from isomorph MD at the same dt only by its table: about 1e-10 spacings at
  N = 100000, and that difference falls as N^-2 between N = 1000 and 10000.

The binary is $ISOMORPH_BIN, else the validation's find_binary (cargo build --release).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))
import common  # noqa: E402  (papers/common.py: the papers' shared test helpers)


def load():
    """This folder's reproduce.py, under its own module name (papers/common.py)."""
    return common.load_reproduce(HERE, "three_codes_reproduce")


@pytest.fixture(scope="module")
def small():
    rp = load()
    binary = rp.lc.find_binary(quiet=True)
    with tempfile.TemporaryDirectory(prefix="three-codes-test-") as tmp:
        results = rp.study(binary, n=100, duration=1.0, dts=[0.05, 0.025], tables=[1000, 10000, 100000],
                           work=Path(tmp), log=lambda _: None)
    results["summary"] = rp.summarise(results)
    return results


def rows(results, code, table_n=None):
    return sorted((r for r in results["runs"] if r["code"] == code and r["table_n"] == table_n),
                  key=lambda r: r["dt"])


def test_md_and_spam_are_the_same_map(small):
    for row in rows(small, "isomorph SPAM"):
        assert row["difference_from_md"] < 1e-13, row


def test_every_code_is_second_order_in_dt(small):
    orders = small["summary"]["orders_in_dt"]
    for name in ["isomorph MD", "isomorph SPAM", "LAMMPS table N=100000"]:
        assert abs(orders[name]["trajectory"] - 2.0) < 0.3, (name, orders[name])


def test_lammps_differs_from_md_only_by_its_table(small):
    for dt in small["dts"]:
        fine = next(r for r in rows(small, "LAMMPS", 100000) if r["dt"] == dt)
        assert fine["difference_from_md"] < 1e-8, fine
        assert fine["difference_from_md"] < 1e-3 * fine["trajectory_error"], fine
    table = dict(small["summary"]["table_difference_at_smallest_dt"])
    import math
    order = math.log(table[10000] / table[1000]) / math.log(10)
    assert -2.6 < order < -1.5, table
