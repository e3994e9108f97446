"""The variable pool: contiguous family blocks, ids that decode back to (family, index)."""

from __future__ import annotations

import numpy as np
import pytest

from pomsat.compiler.varpool import Family, VarPool


def test_ids_decode_back_to_family_and_index() -> None:
    pool = VarPool()
    a = pool.family("A", (2, 3, 4), ("memory", "observation", "action"))
    c = pool.family("C", (5, 2), ("state", "memory"))
    assert a.base == 1 and c.base == 1 + 24 and pool.top == 24 + 10
    for fam in (a, c):
        for flat in range(fam.size):
            var = fam.base + flat
            idx = fam.index(var)
            assert fam.id(*idx) == var
            assert pool.owner(var) is fam
    assert pool.owner(pool.top + 1) is None
    grid = np.arange(5)[:, None], np.arange(2)[None, :]
    assert (c.ids(*grid).reshape(-1) == np.arange(c.base, c.base + 10)).all()
    assert Family.from_json(a.as_json()) == a
    with pytest.raises(ValueError):
        pool.family("A", (1,), ("x",))
