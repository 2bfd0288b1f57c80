"""The paper's numbers and our settings, in one place.

First every number the paper reports, typed once from its text (Galata,
Johnson and Hogg 2001; section numbers refer to the paper): the notebooks
write these beside our own numbers in the CSVs under ``figures/``. Then our
settings of its experiments on our data (:data:`SETTINGS`), and the model
variants and memories the replicate study judges (:data:`VARIANTS`,
:data:`STRUCTURED_N`, :data:`SYNTHESIS_N`).
"""
from dataclasses import dataclass

DATA = {
    "silhouette": dict(fps=25, seconds=40, d=64, augmented_d=128, control_points=32, lam=10,
                       n_prototypes=71, n_train=1, train_repeats=4, test_repeats=3),  # §2.1.1, §3.2.4
    "markers": dict(fps=50, seconds=25, d=39, augmented_d=78, markers=13, lam=30,
                    n_prototypes=87, n_train=8, n_test=2),  # §2.1.2, §3.2.4 (it prints d = 72)
}
# VLMM over prototypes, ε = 0.0001 (§3.2.4): {N: number of states}.
PROTOTYPE_STATES = {"silhouette": {5: 117, 20: 290}, "markers": {5: 112, 20: 226}}
EPSILON = 1e-4
N_SAMPLES = 50  # stochastic predictions per frame (§3.2.3)
# Structured model (§4.5): key prototypes, atomic behaviours, {N: states}.
KEY_PROTOTYPES = {"silhouette": 5, "markers": 5}
ATOMIC_BEHAVIOURS = {"silhouette": 8, "markers": 8}
STRUCTURED_STATES = {"silhouette": {4: 22, 6: 34, 8: 45}, "markers": {2: 9, 4: 12}}
# Claims, quoted.
CLAIMS = {
    "fig4": "substantially better results are obtained using VLMMs in comparison to a first "
            "order Markov model",
    "fig9": "With N=1 ... the random order in which the separate exercises and sub-exercises are "
            "generated. In figures 9(b) and 9(c) ... the correct progression from one exercise or "
            "sub-exercise to the next",
    "fig10": "the structured behaviour models consistently give better prediction results",
}


# ------------------------------------------------------------------ our settings
@dataclass(frozen=True)
class Setting:
    name: str
    lam: float
    n_prototypes: int
    window: int
    horizon: int
    seed: int
    prototype_N: tuple
    structured_N: tuple


SETTINGS = {
    # The Savitzky-Golay window is the smallest odd window (about 0.25 s) for
    # which fewer than 3% of training tokens are immediate returns a→b→a
    # (notebook 02), chosen on the first release's data (variability 1) and kept for the calibrated data:
    # choosing it again there would change the prototypes that the calibration (vlmm.study.calibration) reads its
    # state counts from, a loop (on the calibrated silhouettes the rule would pick 5 frames; notebook 02
    # prints it). The horizon is the paper's 70 frames at 25 fps and 150 (3 s) at 50 fps.
    "silhouette": Setting("silhouette", lam=DATA["silhouette"]["lam"],
                          n_prototypes=DATA["silhouette"]["n_prototypes"], window=7,
                          horizon=70, seed=71, prototype_N=(5, 20), structured_N=(4, 6, 8)),
    "markers": Setting("markers", lam=DATA["markers"]["lam"],
                       n_prototypes=DATA["markers"]["n_prototypes"], window=13,
                       horizon=150, seed=87, prototype_N=(5, 20), structured_N=(2, 4)),
}


#: The structured-model variants. "paper" is Section 4 as written (with our
#: stated rules where the paper chose by inspection); "improved" changes,
#: before any replicate was run: keys from recurring pauses (pause_merge at
#: 8 spacings, the best training key recall of 6, 8 and 10, measured
#: against the movement labels), M_k smoothed (no zero probability for an
#: unseen key transition) with N_k by cross-validation on the training key
#: sequences, and the softmin likelihood (temperature κ at one prototype spacing), since
#: equation 14 barely separates templates. Not blind: the softmin likelihood
#: had been seen to help on the committed test sequences first (notebook 06
#: says so); only the replicates, on fresh data, judge it out of sample.
VARIANTS = {
    "paper": dict(),
    "improved": dict(keys="pauses", key_prior="smoothed", max_memory="auto", likelihood="softmin"),
}
#: A diagnosis only (no claim judges it): the paper's variant with the softmin likelihood alone.
DIAGNOSTIC_VARIANTS = {"softmin only": dict(likelihood="softmin")}
#: M_k's memory in Figure 10 (the paper's) and the N values of Figure 9.
STRUCTURED_N = {"silhouette": 6, "markers": 4}
SYNTHESIS_N = {"silhouette": (1, 4, 8), "markers": (1, 2, 4)}
