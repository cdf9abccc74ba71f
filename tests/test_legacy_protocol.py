"""Blocks written for the 0.1 protocol run through the adapter, with the keywords 0.1 passed."""

import numpy as np
import pytest

from adcs_toolbox.sim import Block, Diagram, Port, StateLayout, simulate


class KeywordOnlyNoise(Block):
    """0.1 style: ``rng`` keyword-only in both methods, ``y`` through ``**kwargs``."""

    outputs = (Port("n", (1,)),)
    n_states = 1
    feedthrough = False
    uses_rng = True
    update_uses_output = True

    def output(self, t, x, u, *, rng):
        return {"n": rng.standard_normal((1,))}

    def update(self, t, x, u, dt, **kwargs):
        return x + kwargs["y"]["n"] + 0.0 * kwargs["rng"].standard_normal((1,))


class SameOnNewProtocol(Block):
    outputs = (Port("n", (1,)),)
    state = StateLayout(total=1)
    feedthrough = False

    def output(self, t, x, u, ctx):
        return {"n": ctx.rng.standard_normal((1,))}

    def update(self, t, x, u, dt, ctx):
        return x + ctx.outputs["n"] + 0.0 * ctx.rng.standard_normal((1,))


def test_keyword_only_rng_and_kwargs_blocks_of_0_1_run_unchanged():
    with pytest.warns(DeprecationWarning, match="0.1 call signature"):
        old = simulate(Diagram([KeywordOnlyNoise("b")]), 0.05, 0.01, batch=3, seed=2)
    new = simulate(Diagram([SameOnNewProtocol("b")]), 0.05, 0.01, batch=3, seed=2)
    np.testing.assert_array_equal(old.signals["b.n"], new.signals["b.n"])
