"""Smooth switches used to keep the model's laws continuous with continuous slopes (no solver stalls)."""

from __future__ import annotations

import math

from freefall_sim.model.jit import kernel


@kernel
def smoothstep(x: float, low: float, high: float) -> float:
    """0 below ``low``, 1 above ``high``, cubic with zero end slopes in between."""
    if x <= low:
        return 0.0
    if x >= high:
        return 1.0
    s = (x - low) / (high - low)
    return s * s * (3.0 - 2.0 * s)


@kernel
def softplus(x: float) -> float:
    """log(1 + e^x): ~x for large x, ~e^x for very negative x; no overflow."""
    return x if x > 30.0 else math.log1p(math.exp(x))
