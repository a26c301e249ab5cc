"""How the docs write numbers: one formatter each (a signed number, a percentage, a span, powers of ten)."""

from __future__ import annotations

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def signed(x: float, fmt: str = "+.2g") -> str:
    """``x`` in the format ``fmt`` with a true minus sign (−0.015); a '+' in ``fmt`` writes the plus
    too (+0.01), without it only a negative number has a sign (phases: −27°, 4°)."""
    return format(x, fmt).replace("-", "−")


def sci(x: float, digits: int = 2) -> str:
    """x in the prose's notation: 8.6 × 10⁶ (two significant digits by default)."""
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa} × 10{str(int(exponent)).translate(_SUPERSCRIPT)}"


def pct(x: float, fmt: str = ".2g") -> str:
    """A fraction as a percentage: 0.375 -> '38 %'."""
    return f"{format(100 * x, fmt)} %"


def span(values, fmt: str = ".3g", sep: str = "–") -> str:
    """'lo–hi' of ``values`` in ``fmt``, or one number when both ends read the same."""
    lo, hi = format(min(values), fmt), format(max(values), fmt)
    return lo if lo == hi else f"{lo}{sep}{hi}"


def signed_span(values, fmt: str = "+.2f") -> str:
    """'lo to hi' of signed numbers, or one number when both ends read the same."""
    lo, hi = signed(min(values), fmt), signed(max(values), fmt)
    return lo if lo == hi else f"{lo} to {hi}"


def band_counts(n_l: int, n_s: int) -> str:
    """The paper's way of writing a band count: 2 L + 1 S, 1 L, none."""
    parts = [f"{n} {kind}" for n, kind in ((n_l, "L"), (n_s, "S")) if n]
    return " + ".join(parts) or "none"


def mm(x) -> str:
    """A length in m as mm with one decimal, '-' for None."""
    return "-" if x is None else f"{1e3 * x:.1f}"
