"""Behaviour models: one interface for the paper's two methods.

A behaviour model learns from sequences of configuration vectors C, each of
shape (n_frames, d), and then generates, predicts and extrapolates behaviour
at the data frame rate. Both of the paper's models are behaviour models:

* :class:`PrototypeVLMM` (Section 3.2): prototypes of the augmented
  configuration space (equations 2-3) and a VLMM over the prototype sequence;
* :class:`vlmm.StructuredModel` (Section 4): key prototypes, atomic
  behaviours and a VLMM M_k over keys, on top of the same prototypes.

They share every call, so one can be swapped for the other in one line::

    model = PrototypeVLMM(n_prototypes=71, lam=10, max_memory=5, rng=0).fit(train)
    C = model.generate(200, rng=0)                           # (200, d)
    futures = model.predict(history, horizon=20, n_samples=8, rng=0)  # (8, 20, d)
    best = model.extrapolate(history, horizon=20)           # (20, d)
    err = predictor_error(model, test, horizon=20, n_samples=8, rng=0)
    model.save("model.json"); PrototypeVLMM.load("model.json")

A model turns prototype sequences into frames the same way (equation 8 and
cubic Hermite interpolation); the two differ only in how they produce the
prototypes, which is what a subclass writes: ``_fit_structure`` (learn from
the prototype sequences), ``_begin`` (chains for entirely synthetic
behaviour), ``_start`` (chains continuing observed behaviour) and ``_grow``
(more prototypes for every chain).

Settings are constructor arguments; what ``fit`` learns ends in ``_``
(scikit-learn's convention). ``fit`` makes its random Generator from ``rng``
anew, so fitting the same object twice on the same data gives the same model.
"""
import copy
from dataclasses import dataclass

import numpy as np

from ._base import Estimator
from ._checks import (
    check_float,
    check_index_array,
    check_int,
    check_mode,
    check_rng,
    check_window,
)
from .interpolation import hermite
from .prediction import (
    MAX_TOKENS,
    Continuations,
    append_tokens,
    as_sequences,
    interval_tables,
    knot_times,
    online_tokens,
    predicted_frames,
)
from .prototypes import Prototypes, smallest_window
from .vlmm import VLMM

FORMAT = "vlmm-behaviour-model"
VERSION = 1
#: The derivative windows ``window="auto"`` tries, smallest first (odd, 3 to 31 frames).
WINDOWS = tuple(range(3, 32, 2))
#: The flicker rule's limit: the share of tokens that return at once to the one before last.
FLICKER_LIMIT = 0.03
# Prototypes a chain of the prototype VLMM starts with; it grows by half its
# length (at least this many) until it covers the horizon. At the typical 1-3
# frames between prototypes, 16 cover most horizons of a second or less at once.
FIRST_TOKENS = 16


@dataclass
class Knots:
    """The prototypes behind generated frames: what :meth:`BehaviourModel.generate` interpolated.

    Attributes
    ----------
    tokens : ndarray of int, shape (n_knots,)
        Prototype indices, in order.
    times : ndarray, shape (n_knots,)
        The frame each is reached at (equation 8), from 0.
    templates : ndarray of int, shape (n_templates, 3), or None
        (Structured models) each atomic behaviour used, as (key i, key j,
        template l of α_ij); l = -1 where M_k named a pair of keys no
        training instance joined and the model jumped straight between them.
    template_frames : ndarray of int or None
        The frame each template starts at.
    """
    tokens: np.ndarray
    times: np.ndarray
    templates: np.ndarray = None
    template_frames: np.ndarray = None


def _check_window_setting(window):
    if isinstance(window, str):
        if window != "auto":
            raise ValueError(f"window must be 'auto', None or an odd integer >= 3, got {window!r}")
        return window
    return check_window(window)


def _check_rng_setting(rng):
    if rng is None or isinstance(rng, np.random.Generator):
        return rng
    check_rng(rng)  # raises the TypeError for anything else
    return int(rng)


class BehaviourModel(Estimator):
    """What every behaviour model shares (see the module docstring); not used directly.

    Parameters
    ----------
    n_prototypes : int, optional
        Number of prototypes (71 for the paper's silhouettes, 87 for its markers).
    lam : float, optional
        λ of equation 2 (10 and 30 in the paper).
    window : "auto", int or None
        Savitzky-Golay window for Ċ (:func:`vlmm.configuration.derivative`).
        ``"auto"`` (the default) chooses it on the training data by the
        replication's rule (notebook 02): the smallest odd window of
        :data:`WINDOWS` whose trial prototypes (one k-means restart, the
        model's seed) give fewer than :data:`FLICKER_LIMIT` immediate returns
        a→b→a (:func:`vlmm.prototypes.smallest_window`); with the paper's
        settings it picks 7 frames for the silhouettes and 13 for the markers,
        what every notebook uses. None is the central difference, which
        leaves 14-34% flicker on our data.
    rng : int, numpy.random.Generator or None
        Seed of ``fit``'s random draws (the prototypes' k-means). A Generator
        is copied at each ``fit``, so refitting gives the same model.
    prototypes : Prototypes, optional
        Fitted prototypes to use instead of learning them (then leave
        ``n_prototypes``, ``lam`` and ``window`` out, or give their values).
    n_init : int
        k-means restarts for the prototypes.

    Settings are stored as given and checked by :meth:`fit` (scikit-learn's
    convention: ``get_params``, ``set_params`` and ``sklearn.base.clone``
    work). **Which defaults come from the replication's synthetic data**: the
    default ``window="auto"`` (the flicker rule and its
    :data:`FLICKER_LIMIT`), the values of ``n_prototypes`` and ``lam`` quoted
    here (the paper's, for its own data) and ``max_memory=5`` (the paper's N)
    were chosen on, or for, the synthetic stand-ins of the paper's data. On
    other data they can be far from best: on a real motion capture (notebook
    09, acting) held-out error on the training part preferred the plain
    central difference (``window=None``) to the flicker rule's 11-frame
    window. Choose them on your own training sequences by held-out
    prediction error with :func:`vlmm.tuning.select` (rolling origin, warm
    start), and N also by the VLMM's own held-out log-loss
    (``max_memory=(1, 2, 3, 5, 8)``, a grid: :class:`vlmm.VLMM`).

    Attributes (after fit)
    ----------------------
    window_ : int or None
        The derivative window in use (the prototypes').
    window_selection_ : pandas.DataFrame
        Only when ``window="auto"`` chose it: ``window, tokens, flicker`` for
        each window tried.
    """

    _fitted_names = ("prototypes_",)

    def __init__(self, n_prototypes=None, lam=None, window="auto", rng=None, prototypes=None, n_init=5):
        self.n_prototypes = n_prototypes
        self.lam = lam
        self.window = window
        self.rng = rng
        self.prototypes = prototypes
        self.n_init = n_init

    def _check_params(self):
        """The prototypes' settings, checked: (n_prototypes, lam, window) in effect."""
        check_int(self.n_init, "n_init", minimum=1)
        _check_rng_setting(self.rng)
        n_prototypes, lam, window = self.n_prototypes, self.lam, self.window
        prototypes = self.prototypes
        if prototypes is not None:
            if not isinstance(prototypes, Prototypes):
                raise TypeError(f"prototypes must be a vlmm.Prototypes, got {type(prototypes).__name__}")
            if not prototypes.__sklearn_is_fitted__():
                raise ValueError("prototypes are not fitted: fit them or leave prototypes out")
            if prototypes.lam is None:
                raise ValueError("prototypes must know λ: make them with Prototypes(..., lam=...)")
            given = dict(n_prototypes=n_prototypes, lam=lam, window=window)
            theirs = dict(n_prototypes=prototypes.n_prototypes, lam=prototypes.lam, window=prototypes.window)
            for name, value in given.items():
                if value not in (None, "auto") and value != theirs[name]:
                    raise ValueError(f"{name}={value} differs from the given prototypes' {theirs[name]}")
            n_prototypes, lam = theirs["n_prototypes"], theirs["lam"]
            if window != "auto":
                window = theirs["window"]
        elif n_prototypes is None or lam is None:
            raise ValueError("give n_prototypes and lam (or fitted prototypes=)")
        return (check_int(n_prototypes, "n_prototypes", minimum=1), check_float(lam, "lam", minimum=1e-12),
                _check_window_setting(window))

    # ------------------------------------------------------------------ fitting
    def fit(self, sequences):
        """Learn the model from training sequences.

        Parameters
        ----------
        sequences : ndarray of shape (n_frames, d), Sequence, or a list of them
            Configuration vectors C (equation 4), one array per sequence.

        Returns
        -------
        self
        """
        n_prototypes, lam, window = self._check_params()
        self._check_structure_params()
        Cs = as_sequences(sequences)
        rng = copy.deepcopy(self.rng) if isinstance(self.rng, np.random.Generator) else \
            np.random.default_rng(self.rng)
        protos = self.prototypes
        self.__dict__.pop("window_selection_", None)
        if protos is None:
            Cs = [self._check_length(C, f"sequences[{i}]", window) for i, C in enumerate(Cs)]
            if window == "auto":
                self.window_selection_, window = self._choose_window(Cs, rng, n_prototypes, lam)
            protos = Prototypes(n_prototypes, lam=lam, window=window, rng=rng, n_init=self.n_init).fit(Cs)
        elif Cs[0].shape[1] != protos.dim:
            raise ValueError(f"the sequences have {Cs[0].shape[1]} dimensions but the prototypes "
                             f"have {protos.dim}")
        self._set_prototypes(protos)
        self._fit_structure([self._tokens(C)[0] for C in Cs], rng, Cs)
        return self

    def _check_structure_params(self):
        """Check the settings of the model built on the prototypes (each model's own)."""

    def _choose_window(self, Cs, rng, n_prototypes, lam):
        """The derivative window by the flicker rule (``window="auto"``), and the table of windows tried.

        The trial prototypes are seeded with the model's seed (an int), or a
        draw from a copy of its Generator, so that the fit that follows is
        the one ``window=<the chosen window>`` gives. If no window passes, the
        one with the least flicker is used (the smallest, on ties).
        """
        shortest = min(C.shape[0] for C in Cs)
        windows = [w for w in WINDOWS if w <= shortest]
        seed = self.rng if isinstance(self.rng, int) else int(copy.deepcopy(rng).integers(2 ** 32))
        table, window = smallest_window(Cs, windows, n_prototypes, lam, rng=seed, limit=FLICKER_LIMIT)
        if window is None:
            window = int(table["window"][table["flicker"].idxmin()])
        return table, window

    @property
    def window_(self):
        """The derivative window in use: the prototypes' (chosen by ``window="auto"``, given, or theirs)."""
        self._check_fitted()
        return self.prototypes_.window

    def _set_prototypes(self, protos):
        self.prototypes_ = protos
        # Equation 8 between every pair of prototypes, used at every knot.
        self._between = interval_tables(protos, protos.configuration[:1], protos.velocity[:1])[0]

    def predictable_frames(self, n_frames):
        """The frames of an ``n_frames`` sequence that can be predicted from: those with a full derivative window."""
        return np.arange(self._width - 1, n_frames)

    @property
    def _width(self):
        return 3 if self.prototypes_.window is None else self.prototypes_.window

    def _check_length(self, C, name, window=None):
        """C, refused if shorter than a derivative window (before fit: ``window``; "auto": the smallest it can choose)."""
        if hasattr(self, "prototypes_"):
            width = self._width
        else:
            width = 3 if window in (None, "auto") else window
        if C.shape[0] < width:
            raise ValueError(f"{name} has {C.shape[0]} frames, fewer than the derivative window of {width}")
        return C

    def check_sequence(self, C, name="C"):
        """C as a float array, checked: 2-D, finite, the model's d, at least one derivative window."""
        self._check_fitted()
        (C,) = as_sequences(C, name)
        if C.shape[1] != self.prototypes_.dim:
            raise ValueError(f"{name} has {C.shape[1]} dimensions but the model has {self.prototypes_.dim}")
        return self._check_length(C, name)

    def prototype_sequence(self, C):
        """Equation 3 for new data: the prototype sequence of C and the frame each token starts at."""
        return self._tokens(self.check_sequence(C))

    def _tokens(self, C):
        return self.prototypes_.tokens(C, return_frames=True)

    # ------------------------------------------------------------- generation
    def generate(self, n_frames, rng=None, mode="stochastic", start=None, return_knots=False):
        """Entirely synthetic behaviour at the data frame rate.

        Parameters
        ----------
        n_frames : int
        rng : numpy.random.Generator, int or None
        mode : {"stochastic", "ml"}
            Sample every choice (start state, transitions, templates) or take
            the most likely one.
        start : int, tuple or None
            Start state of the model's VLMM (index or memory); None draws it
            from π (``"stochastic"``) or takes the most probable (``"ml"``).
        return_knots : bool
            Also return the :class:`Knots` (prototypes, their times and, for
            structured models, templates) the frames interpolate.

        Returns
        -------
        C : ndarray, shape (n_frames, d)
        knots : Knots
            With ``return_knots=True``.
        """
        knots, chain = self._sample_knots(n_frames, rng, mode, start)
        P = self.prototypes_
        C, _ = hermite(P.configuration[knots.tokens], P.velocity[knots.tokens], times=np.arange(n_frames))
        if not return_knots:
            return C
        return C, self._describe(knots, chain)

    def generate_knots(self, n_frames, rng=None, mode="stochastic", start=None):
        """The :class:`Knots` of :meth:`generate`, without interpolating the frames.

        The same random draws as ``generate(n_frames, rng, mode, start,
        return_knots=True)``, so the same knots, at a fraction of the cost
        when only the sequence of prototypes (or atomic behaviours) matters,
        as for the order statistics of Figure 9.
        """
        return self._describe(*self._sample_knots(n_frames, rng, mode, start))

    def _sample_knots(self, n_frames, rng, mode, start):
        """Knots (tokens and times) reaching frame ``n_frames - 1``, and the chain they came from."""
        self._check_fitted()
        n_frames = check_int(n_frames, "n_frames", minimum=1)
        mode = check_mode(mode)
        rng = check_rng(rng)
        tokens, length, chain = self._begin(rng, mode, start)
        times = self._knots(tokens[0, :length[0]])
        while times[-1] < n_frames - 1:
            new, new_length, chain = self._grow(chain, tokens.shape[1], rng, mode)
            tokens, length = np.hstack([tokens[:, :length[0]], new[:, :new_length[0]]]), length + new_length
            times = self._knots(tokens[0])
        last = int(np.searchsorted(times, n_frames - 1)) + 1
        return Knots(tokens[0, :last], times[:last]), chain

    def _knots(self, tokens):
        return np.concatenate([[0.0], np.cumsum(self._between[tokens[:-1], tokens[1:]])])

    def _describe(self, knots, chain):
        return knots

    # ------------------------------------------------------------- prediction
    def continuations(self, C, horizon, n_samples=50, rng=None, mode="stochastic", frames=None,
                      beyond_data=False, **options):
        """Continuations of observed behaviour from frames of C (Sections 3.2.2 and 4.4).

        At each frame t the model reads C[:t + 1] only (recognition, with
        derivatives estimated online) and generates ``n_samples``
        continuations, as prototypes with knot times.

        Parameters
        ----------
        C : ndarray, shape (n_frames, d)
        horizon : int
            Frames ahead the continuations must cover.
        n_samples : int
            Continuations per frame.
        rng : numpy.random.Generator, int or None
        mode : {"stochastic", "ml"}
        frames : array_like of int, optional
            The frames to continue from (each with a full derivative window);
            default every such frame.
        beyond_data : bool
            Cover the whole horizon even past the end of C (for prediction);
            by default a chain stops where C does (for scoring).
        **options
            Model-specific (:class:`~vlmm.StructuredModel`: ``next_keys``, an
            oracle for diagnosis).

        Returns
        -------
        Continuations
        """
        C = self.check_sequence(C)
        horizon = check_int(horizon, "horizon", minimum=1)
        n_samples = check_int(n_samples, "n_samples", minimum=1)
        mode = check_mode(mode)
        rng = check_rng(rng)
        online = online_tokens(self.prototypes_, C)
        if frames is None:
            frames = np.flatnonzero(online.valid)
        else:
            frames = check_index_array(frames, "frames", C.shape[0]).ravel()
            if not online.valid[frames].all():
                raise ValueError("frames holds frames before the first full derivative window")
        _, from_frame = interval_tables(self.prototypes_, C, online.Cdot)
        frame, tokens, length, chain = self._start(online, frames, n_samples, rng, mode, **options)
        pad = np.arange(tokens.shape[1])[None, :] >= length[:, None]
        times = knot_times(from_frame[frame, tokens[:, 0]], tokens, self._between, pad)
        need = np.full(frame.size, float(horizon)) if beyond_data else \
            np.minimum(horizon, C.shape[0] - 1 - frame).astype(float)
        while tokens.shape[1] < MAX_TOKENS and not np.all(times[:, -1] >= need):
            new, new_length, chain = self._grow(chain, tokens.shape[1], rng, mode)
            tokens, times, length = append_tokens(tokens, times, length, new, new_length, self._between)
        return Continuations(frame, online.Cdot, tokens, times)

    def predict(self, history, horizon, n_samples=50, rng=None, mode="stochastic"):
        """Futures of observed behaviour: what may follow the last frame of ``history``.

        Parameters
        ----------
        history : ndarray, shape (n_frames, d)
            What has been observed (at least one derivative window).
        horizon : int
            Frames to predict.
        n_samples : int
        rng : numpy.random.Generator, int or None
        mode : {"stochastic", "ml"}

        Returns
        -------
        ndarray, shape (n_samples, horizon, d)
            Predicted C_{t+1} .. C_{t+horizon}, t the last frame of ``history``
            (NaN only if a chain of :data:`~vlmm.prediction.MAX_TOKENS`
            prototypes still falls short of the horizon).
        """
        C = self.check_sequence(history, "history")
        horizon = check_int(horizon, "horizon", minimum=1)
        cont = self.continuations(C, horizon, n_samples, rng, mode, frames=[C.shape[0] - 1],
                                  beyond_data=True)
        P = self.prototypes_
        return predicted_frames(C, cont, P.configuration, P.velocity, horizon)

    def extrapolate(self, history, horizon):
        """The maximum-likelihood future after ``history`` (Figure 7), shape (horizon, d)."""
        return self.predict(history, horizon, n_samples=1, mode="ml")[0]

    # ------------------------------------------------------------ persistence
    def settings(self):
        """The constructor's settings (what :meth:`save` stores besides the fitted parts)."""
        out = {name: getattr(self, name) for name in self._setting_names}
        out["rng"] = self.rng if not isinstance(self.rng, np.random.Generator) else None
        return out

    _setting_names = ("n_prototypes", "lam", "window", "n_init")

    def to_dict(self):
        """The fitted model as JSON-ready data (prototypes, settings and the learned parts)."""
        self._check_fitted()
        return {"format": FORMAT, "version": VERSION, "model": type(self).__name__,
                "settings": self.settings(), "prototypes": self.prototypes_.to_dict(),
                "fitted": self._fitted_dict()}

    @classmethod
    def from_dict(cls, data, source="model data"):
        """Rebuild a model from :meth:`to_dict` output, checking it."""
        def bad(why):
            return ValueError(f"{source} is not a valid {cls.__name__}: {why}")
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise bad(f"'format' must be {FORMAT!r}")
        if data.get("version") != VERSION:
            raise bad(f"unsupported version {data.get('version')!r} (this library reads {VERSION})")
        if data.get("model") != cls.__name__:
            raise bad(f"it holds a {data.get('model')!r}; load it with that class")
        try:
            protos = Prototypes.from_dict(data["prototypes"])
            return cls._restore(data["settings"], protos, data["fitted"])
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise bad(str(exc)) from None


class PrototypeVLMM(BehaviourModel):
    """A VLMM over prototypes (Section 3.2): the paper's first behaviour model.

    Training data become prototype sequences (nearest prototype of each
    augmented vector F_t, repeats removed: equations 2-3), and a VLMM
    M_p is trained on them. Generation traverses M_p and interpolates the
    prototypes it emits (Section 3.2.1); prediction locates the current
    state in recognition mode, with the paper's back-off, and generates
    from it (Section 3.2.2).

    Parameters
    ----------
    n_prototypes, lam, window, rng, prototypes, n_init
        See :class:`BehaviourModel`.
    max_memory : int or sequence of int
        N of the VLMM (``max_memory=1, epsilon=0``: the first-order Markov
        model). The default 5 is the paper's, used on the replication's
        synthetic data; a grid chooses N by M_p's cross-validated held-out
        log-loss (:class:`~vlmm.VLMM`), :func:`vlmm.tuning.select` by held-out E_T.
    epsilon : float or "auto"
        ε of equation 5 (``"auto"``: chosen by cross-validation, see :class:`~vlmm.VLMM`).

    Attributes (after fit, or when built by :meth:`from_parts`)
    -----------------------------------------------------------
    prototypes_ : Prototypes
    vlmm_ : VLMM
        M_p, the token-level VLMM.
    max_memory_, epsilon_ : int, float
        M_p's N and ε (``epsilon_`` the chosen one with ``epsilon="auto"``).
    selection_ : pandas.DataFrame
        Only when ε was chosen: M_p's cross-validation table (:class:`vlmm.VLMM`).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 12 * np.pi, 600)
    >>> C = 0.5 + 0.3 * np.column_stack([np.cos(t), np.sin(2 * t)])   # (600, 2): a figure of eight
    >>> model = PrototypeVLMM(n_prototypes=12, lam=10, max_memory=3, rng=0).fit(C)
    >>> model.generate(50, rng=1).shape, model.predict(C[:100], horizon=10, n_samples=4, rng=2).shape
    ((50, 2), (4, 10, 2))
    """

    _fitted_names = ("prototypes_", "vlmm_")
    _setting_names = BehaviourModel._setting_names + ("max_memory", "epsilon")

    def __init__(self, n_prototypes=None, lam=None, window="auto", max_memory=5, epsilon=1e-4, rng=None,
                 prototypes=None, n_init=5):
        super().__init__(n_prototypes, lam, window, rng, prototypes, n_init)
        self.max_memory = max_memory
        self.epsilon = epsilon

    def _check_structure_params(self):
        VLMM(self.max_memory, self.epsilon)._check_params()  # as the token-level model will

    @classmethod
    def from_parts(cls, prototypes, vlmm, **settings):
        """A model ready to use, from fitted prototypes and a VLMM fitted on their prototype sequences.

        Parameters
        ----------
        prototypes : Prototypes
            Fitted, knowing λ.
        vlmm : VLMM
            Fitted on token sequences of ``prototypes`` (its symbols index them).
        **settings
            Other settings of the model (``rng``, ``n_init``); ``max_memory``
            and ``epsilon`` are the VLMM's. Calling :meth:`fit` on the result
            refits M_p on new data with these settings and prototypes.

        Returns
        -------
        PrototypeVLMM
        """
        if not isinstance(vlmm, VLMM):
            raise TypeError(f"vlmm must be a vlmm.VLMM, got {type(vlmm).__name__}")
        vlmm._check_fitted()
        model = cls(prototypes=prototypes, max_memory=vlmm.max_memory, epsilon=vlmm.epsilon, **settings)
        model._check_params()
        model._check_structure_params()
        if vlmm.n_symbols_ > prototypes.n_prototypes:
            raise ValueError(f"the VLMM has {vlmm.n_symbols_} symbols but there are only "
                             f"{prototypes.n_prototypes} prototypes")
        model._set_prototypes(prototypes)
        model._set_vlmm(vlmm)
        return model

    def _fit_structure(self, tokens, rng, sequences):
        self._set_vlmm(VLMM(self.max_memory, self.epsilon).fit(tokens, n_symbols=self.prototypes_.n_prototypes))

    def _set_vlmm(self, vlmm):
        self.vlmm_ = vlmm
        self.max_memory_, self.epsilon_ = vlmm.max_memory_, vlmm.epsilon_
        self.__dict__.pop("selection_", None)
        if hasattr(vlmm, "selection_"):
            self.selection_ = vlmm.selection_

    # The three hooks of BehaviourModel: the chain state is the VLMM state.
    def _begin(self, rng, mode, start):
        tokens, states = self.vlmm_.sample(FIRST_TOKENS, rng, start_states=self._start_state(start, rng, mode),
                                           mode=mode)
        return tokens, np.array([FIRST_TOKENS]), states[:, -1]

    def _start_state(self, start, rng, mode):
        if start is None:
            return self.vlmm_.sample_start(1, rng, mode)
        if isinstance(start, (tuple, list)):
            return [self.vlmm_.state_index(start)]
        return check_index_array([start], "start", self.vlmm_.n_states_)

    def _start(self, online, frames, n_samples, rng, mode):
        state = self.online_states(online)
        frame = np.repeat(frames, n_samples)
        tokens, states = self.vlmm_.sample(FIRST_TOKENS, rng, start_states=state[frame], mode=mode)
        return frame, tokens, np.full(frame.size, FIRST_TOKENS), states[:, -1]

    def _grow(self, state, width, rng, mode):
        more = min(max(width // 2, FIRST_TOKENS), max(MAX_TOKENS - width, 1))
        tokens, states = self.vlmm_.sample(more, rng, start_states=state, mode=mode)
        return tokens, np.full(state.size, more), states[:, -1]

    def online_states(self, online):
        """The state of M_p at each frame, recognising what is known then (``online``: OnlineTokens)."""
        settled = self.vlmm_.recognise(online.tokens)
        k = online.settled_index()
        state, prev = settled[k].copy(), online.tokens[k].copy()
        for j in range(online.edge.shape[1]):  # the h frames whose prototype is still provisional
            tok = online.edge[:, j]
            moved = np.flatnonzero(tok != prev)
            state[moved] = self.vlmm_.step(state[moved], tok[moved])
            prev = tok
        return state

    # ------------------------------------------------------------ persistence
    def _fitted_dict(self):
        return {"vlmm": self.vlmm_.to_dict()}

    @classmethod
    def _restore(cls, settings, prototypes, fitted):
        vlmm = VLMM.from_dict(fitted["vlmm"])
        settings = {k: v for k, v in settings.items() if k not in ("max_memory", "epsilon")}
        return cls.from_parts(prototypes, vlmm, **settings)
