"""scikit-learn's estimator contract, without importing scikit-learn.

``sklearn.base.BaseEstimator`` costs 1.4 s and 145 MB of resident memory to
import on the development machine (``import sklearn`` loads scipy.stats and
more), over twice the library's whole import budget (0.6 s, 90 MB; ``make
bench``). :class:`Estimator` gives the same contract by the same protocol,
so scikit-learn's own tools accept every model here: ``sklearn.base.clone``
(it needs only ``get_params``), ``get_params``/``set_params`` with nested
``name__setting`` keys, ``sklearn.utils.validation.check_is_fitted``
(``__sklearn_is_fitted__``), its tags (``__sklearn_tags__``, built only
when scikit-learn asks, so it is already imported) and a repr that shows the
settings that differ from their defaults. tests/test_estimators.py runs
scikit-learn's checks against it.
"""
import inspect
import json
import warnings
from pathlib import Path

from . import _io
from ._checks import not_fitted


def deprecated_alias(name):
    """A read-only property for the pre-0.3 name of the fitted attribute ``name`` (a FutureWarning)."""
    def get(self):
        warnings.warn(f"{type(self).__name__}.{name.rstrip('_')} is deprecated and will be removed in vlmm 0.4; "
                      f"use {name}", FutureWarning, stacklevel=2)
        self._check_fitted()
        return getattr(self, name)
    return property(get, doc=f"Deprecated name of ``{name}`` (kept for one release).")


class Estimator:
    """Settings stored as given in ``__init__``, learned state in attributes ending in ``_``."""

    #: Learned attributes that must exist once ``fit`` has run.
    _fitted_names = ()

    @classmethod
    def _get_param_names(cls):
        init = cls.__init__
        if init is object.__init__:
            return []
        params = [p for p in inspect.signature(init).parameters.values() if p.name != "self"]
        for p in params:
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                raise TypeError(f"{cls.__name__}.__init__ must name every setting (no *args or **kwargs)")
        return sorted(p.name for p in params)

    def get_params(self, deep=True):
        """The settings, by name (with ``deep``, those of settings that are estimators too, as ``name__setting``)."""
        out = {}
        for name in self._get_param_names():
            value = getattr(self, name)
            if deep and hasattr(value, "get_params") and not isinstance(value, type):
                out.update((f"{name}__{k}", v) for k, v in value.get_params().items())
            out[name] = value
        return out

    def set_params(self, **params):
        """Change settings (checked at the next ``fit``); returns self."""
        valid = self.get_params(deep=True)
        nested = {}
        for key, value in params.items():
            name, sep, sub = key.partition("__")
            if name not in valid:
                raise ValueError(f"{key!r} is not a setting of {type(self).__name__}; its settings are "
                                 f"{self._get_param_names()}")
            if sep:
                nested.setdefault(name, {})[sub] = value
            else:
                setattr(self, name, value)
                valid[name] = value
        for name, sub in nested.items():
            valid[name].set_params(**sub)
        return self

    def __repr__(self):
        """The class and the settings that differ from their defaults, in the constructor's order."""
        shown = []
        for p in inspect.signature(type(self).__init__).parameters.values():
            if p.name == "self":
                continue
            value = getattr(self, p.name, None)
            try:
                same = value is p.default or (type(value) is type(p.default) and bool(value == p.default))
            except (TypeError, ValueError):
                same = False
            if not same:
                shown.append(f"{p.name}={value!r}")
        return f"{type(self).__name__}({', '.join(shown)})"

    def __sklearn_is_fitted__(self):
        return all(hasattr(self, name) for name in self._fitted_names)

    def _check_fitted(self, how="fit(sequences)"):
        if not self.__sklearn_is_fitted__():
            raise not_fitted(f"this {type(self).__name__} is not fitted yet: call {how} first")

    # ------------------------------------------------------------ persistence (one for every model)
    def save(self, path):
        """Write the fitted model as versioned JSON (atomically): :meth:`to_dict`'s data."""
        _io.write_text(path, json.dumps(self.to_dict(), separators=(",", ":")) + "\n")

    @classmethod
    def load(cls, path):
        """Read a model written by :meth:`save`; malformed files raise ValueError naming the file."""
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path} is not a {cls.__name__} model file (not text: {exc})") from None
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path} is not a {cls.__name__} model file (truncated or not JSON: {exc})") from None
        return cls.from_dict(data, source=str(path))

    def __sklearn_tags__(self):
        from sklearn.utils import Tags, TargetTags
        # Sequence models: fit takes a list of sequences, not a 2-D table X; no target y.
        return Tags(estimator_type=None, target_tags=TargetTags(required=False), transformer_tags=None,
                    regressor_tags=None, classifier_tags=None, requires_fit=True, non_deterministic=False)
