"""Small pieces of Radiance function-file (.cal) syntax the models write.

Radiance's calc language (rcalc, transfunc, BRTDfunc, bsdf2ttree -f) has if(a, b, c)
(true when a > 0, arguments evaluated lazily), acos, exp, log, sqrt, sin, cos, atan2,
PI, and no local variables, so a quantity used twice is passed as a function argument.
The pyradiance build of rcalc prints nan/inf instead of stopping on a domain error,
so every helper below is guarded: acos of a value slightly outside [-1, 1] and the
power of a non-positive base never reach the C library.
"""
from __future__ import annotations

import math

CAL_HELPERS = """\
{ guarded helpers (the plain library functions return nan/inf on a domain error) }
gonio_clip1(x) = if(x - 1, 1, if(-1 - x, -1, x));
gonio_acos(x) = acos(gonio_clip1(x));
gonio_pow(c, a) = if(c, exp(a*log(c)), 0);
gonio_maxc(c, m) = if(c - m, c, m);
gonio_pos(x) = if(x, x, 0);
gonio_sq(x) = x*x;
"""


def cal_number(x: float) -> str:
    """A float in a form Radiance's calc parser reads back exactly (17 significant digits)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write the non-finite number {x} into a function file")
    text = f"{x:.17g}"
    if "e" in text or "E" in text:
        mant, exp = text.lower().split("e")
        text = f"{mant}e{int(exp)}"
    return text if not text.startswith("-") else f"({text})"


def cal_args(n: int) -> str:
    """'p1, p2, ..., pn' -- the positional parameter names of a model's .cal function."""
    return ", ".join(f"p{k + 1}" for k in range(n))
