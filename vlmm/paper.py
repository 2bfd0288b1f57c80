"""Every number the paper reports, typed once, from its text.

Galata, Johnson and Hogg (2001); section numbers refer to the paper. The
notebooks write these beside our own numbers in the CSVs under ``figures/``.
"""
DATA = {
    "silhouette": dict(fps=25, seconds=40, d=64, augmented_d=128, control_points=32, lam=10,
                       n_prototypes=71, n_train=1, train_repeats=4, test_repeats=3),  # §2.1.1, §3.2.4
    "markers": dict(fps=50, seconds=25, d=39, augmented_d=78, markers=13, lam=30,
                    n_prototypes=87, n_train=8, n_test=2),  # §2.1.2, §3.2.4 (it prints d = 72)
}
# VLMM over prototypes, ε = 0.0001 (§3.2.4): {N: number of states}.
PROTOTYPE_STATES = {"silhouette": {5: 117, 20: 290}, "markers": {5: 112, 20: 226}}
EPSILON = 1e-4
# Prediction horizon (§3.2.4): 1 <= T <= 70 at 25 fps, "about 3 seconds" at 50 fps.
HORIZON_SECONDS = 70 / 25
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
