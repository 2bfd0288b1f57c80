"""Argument checks that fail early with a message naming the argument."""
import numbers

import numpy as np

MODES = ("stochastic", "ml")


_NOT_FITTED = []


def _not_fitted_class():
    """vlmm.NotFittedError, made on first use: a subclass of scikit-learn's, which is imported only then."""
    if not _NOT_FITTED:
        from sklearn.exceptions import NotFittedError as SklearnNotFittedError

        class NotFittedError(SklearnNotFittedError):
            """A model was used before ``fit``: scikit-learn's NotFittedError (a ValueError and an AttributeError).

            It is made when first raised or named (``vlmm.NotFittedError``), so that ``import vlmm`` does not pay
            for importing scikit-learn.
            """
        NotFittedError.__module__ = __name__
        _NOT_FITTED.append(NotFittedError)
    return _NOT_FITTED[0]


def not_fitted(message):
    """A :class:`NotFittedError` with ``message``, to raise."""
    return _not_fitted_class()(message)


def __getattr__(name):
    if name == "NotFittedError":
        return _not_fitted_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_mode(mode, name="mode"):
    """``"stochastic"`` (sample each transition) or ``"ml"`` (take the most likely one)."""
    if not isinstance(mode, str) or mode not in MODES:
        raise ValueError(f"{name} must be 'stochastic' or 'ml', got {mode!r}")
    return mode


def check_window(window, name="window"):
    """A Savitzky-Golay window: None (central differences) or an odd integer >= 3."""
    if window is None:
        return None
    window = check_int(window, name, minimum=3)
    if window % 2 == 0:
        raise ValueError(f"{name} must be odd, got {window}")
    return window


def check_index_array(values, name, size):
    """Integer indices 0 .. size - 1, as an int64 array of any shape."""
    arr = np.asarray(values)
    if arr.dtype == object or arr.dtype.kind == "b" or (arr.size and arr.dtype.kind not in "iu"):
        raise TypeError(f"{name} must hold integers, got dtype {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    if arr.size and (arr.min() < 0 or arr.max() >= size):
        raise ValueError(f"{name} must lie in 0 .. {size - 1}, got values from {arr.min()} to {arr.max()}")
    return arr


def check_int(value, name, minimum=None):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


def check_float(value, name, minimum=None, allow_inf=False):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    value = float(value)
    if np.isnan(value) or (np.isinf(value) and not allow_inf):
        raise ValueError(f"{name} must be finite, got {value}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


def check_rng(rng, name="rng"):
    """A ``numpy.random.Generator``; an int seed or None makes one."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or (isinstance(rng, numbers.Integral) and not isinstance(rng, bool)):
        return np.random.default_rng(rng)
    raise TypeError(f"{name} must be a numpy.random.Generator, an int seed or None, "
                    f"got {type(rng).__name__}")


def check_array(a, name, ndim=None, shape=None, finite=True):
    """A float array with the given number of dimensions, no NaN or infinity."""
    if isinstance(a, (str, bytes)):
        raise TypeError(f"{name} must be an array of numbers, got a string")
    kind = getattr(getattr(a, "dtype", None), "kind", "")
    if kind == "O" and not all(isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) for x in a.flat):
        raise TypeError(f"{name} must be an array of numbers, got an object array holding other things")
    if kind == "c":
        raise TypeError(f"{name} must be real, got complex dtype {a.dtype} (its imaginary part would be lost)")
    if kind in ("U", "S"):
        raise TypeError(f"{name} must be an array of numbers, got dtype {a.dtype}")
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of numbers: {exc}") from None
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    if shape is not None:
        for axis, want in enumerate(shape):
            if want is not None and arr.shape[axis] != want:
                raise ValueError(f"{name} must have shape {shape} (None = any), got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def _symbols_1d(seq, name, n_symbols=None):
    if isinstance(seq, (str, bytes)):
        raise TypeError(f"{name} must hold integer symbols, got a string")
    arr = np.asarray(seq)
    if arr.dtype == object:
        raise TypeError(f"{name} must hold integer symbols, got mixed or ragged values")
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
    if arr.size == 0:
        arr = arr.astype(np.int64)
    elif arr.dtype.kind == "b" or arr.dtype.kind not in "iu":
        raise TypeError(f"{name} must hold integers, got dtype {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    if arr.size and arr.min() < 0:
        raise ValueError(f"{name} holds negative symbols (min {arr.min()})")
    if n_symbols is not None and arr.size and arr.max() >= n_symbols:
        raise ValueError(f"{name} holds symbol {arr.max()}, outside the alphabet 0..{n_symbols - 1}")
    return arr


def check_symbols(seq, name, n_symbols=None, allow_empty=True):
    """One 1-D sequence of non-negative integer symbols as int64."""
    arr = _symbols_1d(seq, name, n_symbols)
    if not allow_empty and arr.size == 0:
        raise ValueError(f"{name} is empty")
    return arr


def check_sequences(sequences, name="sequences", n_symbols=None):
    """One sequence or a list of them, as a list of int64 arrays (none empty).

    A 1-D array, or a list whose items are all scalars, is one sequence; a list
    whose items are all sequences is several.
    """
    if isinstance(sequences, (str, bytes)):
        raise TypeError(f"{name} must be a 1-D integer array or a list of them, got a string")
    if isinstance(sequences, np.ndarray):
        items = [sequences]
    elif isinstance(sequences, (list, tuple)):
        if len(sequences) == 0:
            raise ValueError(f"{name} is empty: give at least one sequence")
        scalar = [np.ndim(s) == 0 and not isinstance(s, (str, bytes)) for s in sequences]
        if all(scalar):
            items = [sequences]
        elif any(scalar):
            raise TypeError(f"{name} mixes symbols and sequences")
        else:
            items = list(sequences)
    else:
        raise TypeError(f"{name} must be a 1-D integer array or a list of them, "
                        f"got {type(sequences).__name__}")
    out = []
    for i, s in enumerate(items):
        label = name if len(items) == 1 else f"{name}[{i}]"
        out.append(check_symbols(s, label, n_symbols, allow_empty=False))
    return out
