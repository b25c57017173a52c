"""Unlearning: removing noisy samples with the help of corrective samples.

After K. Sullivan, A. ElMolla, B. Squires and S. Luke, "Unlearning from Demonstration",
IJCAI 2013. A learner is trained on a small sample set ``S`` (some labels wrong: the
demonstrator slipped). Where the learned model ``M`` errs, the trainer gives *corrective
samples* ``C`` (correctly labelled points that ``M`` misclassifies). Unlearning

1. finds the samples ``B ⊆ S`` that made ``M`` misclassify each corrective sample,
2. decides which ``N ⊆ B`` are likely noise, using two heuristics — *similarity* (a blamed
   sample very like the corrective one but labelled differently is suspect) and *strength in
   numbers* (a blamed sample backed by enough samples of its own label is a correct sample that
   over-generalised into an under-sampled region, and is kept),
3. removes ``N`` and re-learns from ``(S − N) ∪ C``.

Everything is built on scikit-learn estimators (:func:`make_learner`); nothing is re-implemented.

**Step 1, the blamed samples B(c)** (from the model's structure, the same for both flavours):

* K-NN: the ``k`` nearest neighbours of ``c`` whose label is not ``c``'s (the wrong votes).
* Decision tree: the training samples in the leaf ``c`` falls into whose label is not ``c``'s.
* SVM: among the support vectors labelled with the (wrong) predicted class, the
  ``svm_blamed`` (= 2, the paper's SVM parameter) with the largest pull on ``c``,
  ``Σ|dual coefficients| · K(sv, c)``. *Our choice*: the paper's text we follow names the SVM
  parameter (2) but not the rule; we read it as the number of support vectors blamed.

**Step 2, metric flavour** (hyperspheres around the corrective sample in feature space;
α = 0.5, β = 0.5, μ = 2 as fixed by the paper). Let ``R(c)`` be the Euclidean distance from ``c``
to the nearest sample of ``S`` carrying ``c``'s label (∞ if there is none).

Spheres are open (strictly inside), so with α + β = 1 the nearest evidence for ``c``'s class
is never inside either.

* First sphere, radius ``α·R(c)``: a blamed sample inside it is more similar to ``c`` than
  α times the nearest evidence for ``c``'s class. It is noise unless *strength in numbers*
  protects it: at least ``μ`` *other* samples of its label also lie in the first sphere.
* Second sphere, radius ``(α + β)·R(c)``, consulted only when the first sphere holds no blamed
  sample: if it holds exactly one sample of ``S`` and that sample is blamed, it is noise (a lone
  point between the correction and its class's nearest evidence).
* Blamed samples outside both spheres are kept: ``c`` lies in a gap, the error is
  over-generalisation, and adding ``c`` fixes it.

*Our choices* (the text we follow gives only the parameter names and values): the sphere
radii are scaled by ``R(c)``; the second sphere is a widening of the first (β added to α), used
as a fallback; μ counts the other same-label samples in the first sphere.

**Step 2, non-metric flavour** (the model's own structure; threshold τ = 0.9 as fixed by the
paper). A blamed sample ``b`` is noise when the learner refitted on ``(S ∪ C) − {b}`` gives
``b``'s own label a support of at most ``1 − τ`` at ``b``: the leaf's class fraction (trees), the
neighbours' vote share (K-NN), the share of one-vs-one contests won (SVM). *Our choice*: the
text names τ and says accuracy rises or stays level as τ rises towards 1; a stricter noise test
as τ rises is the reading that fits.

*Our choices* for both flavours: all corrective samples are judged against the original ``S``
and ``M`` (not one after another), and ``N`` is the union over them; features are used in the
space given (the table scales them to [0, 1] first, as the learners need).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Learner keys, in the paper's table order, with the row titles used in tables.
LEARNER_TITLES: dict[str, str] = {
    "1nn": "1-NN",
    "3nn": "3-NN",
    "tree": "Decision Tree (Unpruned)",
    "pruned-tree": "Decision Tree (Pruned)",
    "svm": "Support Vector Machine",
}
LEARNERS: tuple[str, ...] = tuple(LEARNER_TITLES)

#: Cost-complexity pruning strength of the "pruned" tree. scikit-learn has no C4.5 confidence
#: pruning; minimal cost-complexity pruning is its post-pruning. At 0.03 a subtree survives only
#: if it lowers the tree's weighted Gini impurity by 0.03 per extra leaf: on a full training
#: pool (75-107 points) that prunes leaves cut out for one or two odd samples (Iris with 1/5
#: noise: about 4 leaves instead of 25). The threshold is absolute, so it prunes less as the
#: pool shrinks (at Φ = 25 % hardly at all), as cost-complexity pruning does.
PRUNED_TREE_CCP_ALPHA = 0.03

FLAVOURS: tuple[str, ...] = ("metric", "non-metric")


@dataclass(frozen=True)
class UnlearningParams:
    """The method's parameters, defaults as the paper fixes them."""

    alpha: float = 0.5       # first hypersphere, scale of R(c)
    beta: float = 0.5        # second hypersphere, added to alpha
    mu: int = 2              # strength in numbers: other same-label samples in the first sphere
    threshold: float = 0.9   # non-metric: noise if own-label support <= 1 - threshold
    svm_blamed: int = 2      # support vectors blamed per corrective sample


@dataclass
class UnlearningResult:
    """``removed``: indices into ``S`` judged noise; ``model``: re-learnt on (S − N) ∪ C."""

    flavour: str
    removed: np.ndarray
    model: Any
    blamed: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


def make_learner(name: str, random_state: int = 0):
    """A fresh scikit-learn estimator for a learner key of :data:`LEARNERS`.

    K-NN: Euclidean, uniform votes. Trees: CART (``DecisionTreeClassifier``), unpruned or
    cost-complexity pruned (:data:`PRUNED_TREE_CCP_ALPHA`). SVM: ``SVC`` with the RBF kernel,
    C = 1, gamma = "scale", one-vs-one decisions. ``random_state`` fixes the trees' tie-breaks.
    """
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.svm import SVC
    from sklearn.tree import DecisionTreeClassifier

    if name == "1nn":
        return KNeighborsClassifier(n_neighbors=1)
    if name == "3nn":
        return KNeighborsClassifier(n_neighbors=3)
    if name == "tree":
        return DecisionTreeClassifier(random_state=random_state)
    if name == "pruned-tree":
        return DecisionTreeClassifier(random_state=random_state, ccp_alpha=PRUNED_TREE_CCP_ALPHA)
    if name == "svm":
        return SVC(kernel="rbf", C=1.0, gamma="scale", decision_function_shape="ovo")
    raise ValueError(f"unknown learner {name!r} (known: {', '.join(LEARNERS)})")


def _kind(model) -> str:
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.svm import SVC
    from sklearn.tree import DecisionTreeClassifier

    if isinstance(model, KNeighborsClassifier):
        return "knn"
    if isinstance(model, DecisionTreeClassifier):
        return "tree"
    if isinstance(model, SVC):
        return "svm"
    raise TypeError(f"unlearning supports KNeighborsClassifier, DecisionTreeClassifier and SVC, "
                    f"not {type(model).__name__}")


def svm_gamma(model, X: np.ndarray) -> float:
    """The RBF width the fitted ``SVC`` used (resolves "scale" and "auto" as scikit-learn does)."""
    gamma = model.gamma
    if gamma == "scale":
        var = float(np.asarray(X, dtype=float).var())
        return 1.0 / (X.shape[1] * var) if var > 0 else 1.0
    if gamma == "auto":
        return 1.0 / X.shape[1]
    return float(gamma)


def blamed_samples(model, X: np.ndarray, y: np.ndarray, x_c: np.ndarray, y_c: Any,
                   svm_blamed: int = 2) -> np.ndarray:
    """Indices into ``(X, y)`` of the samples that made ``model`` (fitted on them) misclassify
    the corrective sample ``(x_c, y_c)``; see the module docstring for the rule per learner."""
    x_c = np.asarray(x_c, dtype=float).reshape(1, -1)
    kind = _kind(model)
    if kind == "knn":
        idx = model.kneighbors(x_c, return_distance=False)[0]
        return np.sort(idx[y[idx] != y_c]).astype(np.int64)
    if kind == "tree":
        leaves = model.apply(X)
        leaf_c = model.apply(x_c)[0]
        return np.flatnonzero((leaves == leaf_c) & (y != y_c)).astype(np.int64)
    from sklearn.metrics.pairwise import rbf_kernel

    predicted = model.predict(x_c)[0]
    sv = model.support_
    sv = sv[y[sv] == predicted]
    if sv.size == 0:
        return np.zeros(0, dtype=np.int64)
    weight = np.abs(model.dual_coef_).sum(axis=0)
    weight = dict(zip(model.support_.tolist(), weight.tolist()))
    pull = np.array([weight[i] for i in sv]) * rbf_kernel(X[sv], x_c, gamma=svm_gamma(model, X))[:, 0]
    order = np.lexsort((sv, -pull))           # largest pull first, ties by index
    return np.sort(sv[order[:svm_blamed]]).astype(np.int64)


def metric_noise(X: np.ndarray, y: np.ndarray, Xc: np.ndarray, yc: np.ndarray,
                 blamed: list[np.ndarray], params: UnlearningParams = UnlearningParams()
                 ) -> np.ndarray:
    """Metric flavour: the indices of ``S = (X, y)`` judged noise, given the blamed sets
    ``blamed[j]`` of each corrective sample ``(Xc[j], yc[j])``."""
    noise: set[int] = set()
    for x_c, y_c, b_set in zip(Xc, yc, blamed):
        if b_set.size == 0:
            continue
        dist = np.sqrt(((X - x_c) ** 2).sum(axis=1))
        own = dist[y == y_c]
        r = float(own.min()) if own.size else np.inf
        in_first = dist < params.alpha * r
        first_blamed = [int(b) for b in b_set if in_first[b]]
        for b in first_blamed:
            companions = int(np.count_nonzero(in_first & (y == y[b]))) - 1
            if companions < params.mu:
                noise.add(b)
        if not first_blamed:
            in_second = np.flatnonzero(dist < (params.alpha + params.beta) * r)
            if in_second.size == 1 and in_second[0] in set(b_set.tolist()):
                noise.add(int(in_second[0]))
    return np.array(sorted(noise), dtype=np.int64)


def label_support(model, x: np.ndarray, label: Any) -> float:
    """How strongly the fitted ``model`` backs ``label`` at ``x``, in [0, 1]: the class
    probability (K-NN vote share, tree leaf fraction) or, for an SVM, the share of its
    one-vs-one contests involving ``label`` that ``label`` wins (``decision_function_shape``
    must then be "ovo", as :func:`make_learner` and :func:`nonmetric_noise` set it)."""
    x = np.asarray(x, dtype=float).reshape(1, -1)
    classes = list(model.classes_)
    if label not in classes:
        return 0.0
    k = classes.index(label)
    if _kind(model) != "svm":
        return float(model.predict_proba(x)[0, k])
    if len(classes) == 2:       # binary SVC: a positive decision means classes[1]
        return float((float(model.decision_function(x)[0]) > 0) == (k == 1))
    if model.decision_function_shape != "ovo":
        raise ValueError("label_support needs an SVC with decision_function_shape='ovo'")
    ovo = model.decision_function(x)[0]
    wins, contests, col = 0, 0, 0
    for i in range(len(classes)):
        for j in range(i + 1, len(classes)):
            if k in (i, j):
                contests += 1
                winner = i if ovo[col] > 0 else j
                wins += int(winner == k)
            col += 1
    return wins / contests


def nonmetric_noise(estimator, X: np.ndarray, y: np.ndarray, Xc: np.ndarray, yc: np.ndarray,
                    blamed: list[np.ndarray], params: UnlearningParams = UnlearningParams()
                    ) -> np.ndarray:
    """Non-metric flavour: blamed sample ``b`` is noise when a fresh clone of ``estimator``
    fitted on ``(S ∪ C) − {b}`` supports ``b``'s label at ``b`` by at most ``1 − threshold``."""
    from sklearn.base import clone

    candidates = sorted({int(b) for b_set in blamed for b in b_set})
    if not candidates:
        return np.zeros(0, dtype=np.int64)
    X_all = np.vstack([X, Xc])
    y_all = np.concatenate([y, yc])
    keep = np.ones(len(y_all), dtype=bool)
    noise = []
    for b in candidates:
        keep[b] = False
        model = clone(estimator)
        if _kind(model) == "knn":
            model.set_params(n_neighbors=min(model.n_neighbors, int(keep.sum())))
        elif _kind(model) == "svm":
            model.set_params(decision_function_shape="ovo")   # label_support reads the contests
        model.fit(X_all[keep], y_all[keep])
        keep[b] = True
        if label_support(model, X[b], y[b]) <= 1.0 - params.threshold + 1e-12:
            noise.append(b)
    return np.array(noise, dtype=np.int64)


def unlearn(estimator, X: np.ndarray, y: np.ndarray, Xc: np.ndarray, yc: np.ndarray,
            flavour: str = "metric", params: UnlearningParams = UnlearningParams(),
            model=None) -> UnlearningResult:
    """Unlearn with corrective samples ``(Xc, yc)``: fit ``estimator`` on ``S = (X, y)`` (or use
    the already fitted ``model``), blame, judge noise by ``flavour`` ("metric" or
    "non-metric"), and re-learn a clone of ``estimator`` on ``(S − N) ∪ C``.

    Corrective samples the model already classifies correctly blame nothing.
    """
    from sklearn.base import clone

    if flavour not in FLAVOURS:
        raise ValueError(f"unknown flavour {flavour!r} (known: {', '.join(FLAVOURS)})")
    X = np.asarray(X, dtype=float)
    y = np.asarray(y)
    Xc = np.asarray(Xc, dtype=float).reshape(-1, X.shape[1])
    yc = np.asarray(yc)
    if model is None:
        model = clone(estimator).fit(X, y)
    wrong = model.predict(Xc) != yc if len(yc) else np.zeros(0, dtype=bool)
    blamed = [blamed_samples(model, X, y, Xc[j], yc[j], params.svm_blamed) if wrong[j]
              else np.zeros(0, dtype=np.int64) for j in range(len(yc))]
    if flavour == "metric":
        removed = metric_noise(X, y, Xc, yc, blamed, params)
    else:
        removed = nonmetric_noise(estimator, X, y, Xc, yc, blamed, params)
    keep = np.ones(len(y), dtype=bool)
    keep[removed] = False
    relearnt = clone(estimator).fit(np.vstack([X[keep], Xc]), np.concatenate([y[keep], yc]))
    all_blamed = (np.unique(np.concatenate(blamed)).astype(np.int64) if blamed
                  else np.zeros(0, dtype=np.int64))
    return UnlearningResult(flavour=flavour, removed=removed, model=relearnt, blamed=all_blamed)
