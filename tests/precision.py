"""How tests compare an output with its committed copy: exactly on Linux x86-64, at the shown precision elsewhere.

The committed figures, CSVs and notebook outputs were made on Linux x86-64,
and another x86-64 CPU's kernels give the same bytes (``make portability``).
Another platform (arm64, e.g. a teaching laptop; macOS or Windows) has other
BLAS kernels, compilers and libm, so its last digits may differ where a value
sits on a rounding boundary. There every word must still be the same (every
verdict, every label) and every decimal number equal to within one unit of
its last shown digit; integers (counts, sizes) must be equal.
``VLMM_SHOWN_PRECISION=1`` asks for the lenient comparison on x86-64 too
(the tests of this module use it).
"""
import os
import platform
import re

NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])")


def exact():
    """Are outputs compared byte for byte here (Linux on x86-64, and not asked otherwise)?

    That is where the outputs were made and measured (``make portability``); macOS and Windows on x86-64
    have other compilers and another libm, so they are judged at the shown precision, as arm64 is.
    """
    return (platform.system() == "Linux" and platform.machine().lower() in ("x86_64", "amd64")
            and not os.environ.get("VLMM_SHOWN_PRECISION"))


def _unit(token):
    """One unit in the last shown digit of a decimal number, or 0 for an integer (which must be equal)."""
    mantissa, _, exponent = token.lower().partition("e")
    if "." not in mantissa and not exponent:
        return 0.0
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def equal_at_shown_precision(a, b):
    """Do two texts say the same words, with numbers equal to within one unit of their last shown digit?

    >>> equal_at_shown_precision("ratio 0.819926 holds", "ratio 0.819927 holds")
    True
    >>> equal_at_shown_precision("ratio 0.819926 holds", "ratio 0.819926 fails")
    False
    >>> equal_at_shown_precision("304 states", "305 states")
    False
    """
    if a == b:
        return True
    if NUMBER.split(a) != NUMBER.split(b):
        return False
    for x, y in zip(NUMBER.findall(a), NUMBER.findall(b)):
        if x != y and abs(float(x) - float(y)) > max(_unit(x), _unit(y)) * (1 + 1e-9):
            return False
    return True


def same(committed, fresh):
    """``committed`` and ``fresh`` (str or bytes) as the tests judge them here."""
    if exact():
        return committed == fresh
    if isinstance(committed, bytes):
        committed, fresh = committed.decode(), fresh.decode()
    return equal_at_shown_precision(committed, fresh)
