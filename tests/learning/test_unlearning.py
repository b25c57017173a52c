"""Unlearning on tiny hand-built sets: each flavour removes planted noise and keeps a correct
sample that over-generalises; the individual rules are pinned one by one."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.datasets import load_iris
from sklearn.svm import SVC

from evoforage.learning import (UnlearningParams, blamed_samples, label_support, make_learner,
                                metric_noise, unlearn)
from evoforage.learning.unlearning import svm_gamma

# Class 0 fills a 3 x 3 grid on the right, class 1 a denser 3 x 5 grid on the left.
CLASS0 = [(x, y) for x in (4.0, 5.0, 6.0) for y in (0.0, 1.0, 2.0)]
CLASS1 = [(x, y) for x in (0.0, 0.5, 1.0) for y in (0.0, 0.5, 1.0, 1.5, 2.0)]
# The demonstrator slipped twice inside class 0's region: a planted noisy pair labelled 1.
NOISE = [(5.5, 1.3), (5.5, 1.7)]
X = np.array(CLASS0 + CLASS1 + NOISE)
Y = np.array([0] * len(CLASS0) + [1] * len(CLASS1) + [1] * len(NOISE))
NOISY = [len(X) - 2, len(X) - 1]
EDGE = CLASS1.index((1.0, 1.0)) + len(CLASS0)      # correct, at class 1's edge
# Corrective samples: three around each noisy point, and one in the gap next to the edge
# point, where class 1 over-generalises (the space between the classes is unsampled).
XC = np.array([(5.4, 1.3), (5.6, 1.3), (5.5, 1.2), (5.4, 1.7), (5.6, 1.7), (5.5, 1.8), (2.2, 1.0)])
YC = np.array([0, 0, 0, 0, 0, 0, 0])
# the SVM below over-generalises class 1 less far into the gap
XC_SVM = np.vstack([XC[:6], [(1.8, 1.0)]])

LEARNER_CASES = {
    "1nn": lambda: make_learner("1nn"),
    "3nn": lambda: make_learner("3nn"),
    "tree": lambda: make_learner("tree"),
    "pruned-tree": lambda: make_learner("pruned-tree"),
    # a narrow-margin RBF SVM, so that the noisy pair is fitted and errs at all (at C = 1000
    # the refitted SVM bends round the gap correction and the non-metric test also drops
    # the corner point (1, 2): a known weakness of leave-one-out judging)
    "svm": lambda: SVC(kernel="rbf", C=100.0, gamma=1.0),
}


@pytest.mark.parametrize("flavour", ["metric", "non-metric"])
@pytest.mark.parametrize("learner", list(LEARNER_CASES))
def test_removes_planted_noise_and_keeps_overgeneralising_sample(learner, flavour):
    xc = XC_SVM if learner == "svm" else XC
    model = LEARNER_CASES[learner]().fit(X, Y)
    assert (model.predict(xc) != YC).all(), "every corrective sample must be misclassified"
    res = unlearn(LEARNER_CASES[learner](), X, Y, xc, YC, flavour=flavour)
    assert set(res.removed.tolist()) == set(NOISY)
    assert EDGE in res.blamed.tolist()          # the edge point was blamed, and judged correct
    assert EDGE not in res.removed.tolist()
    # the re-learnt model follows the corrections and still knows class 1
    assert (res.model.predict(xc[:6]) == 0).all()
    assert res.model.predict([[0.5, 1.0]])[0] == 1


def test_naive_readding_leaves_the_noise_in_place():
    """What unlearning is for: 1-NN on S ∪ C still calls the noisy points class 1."""
    naive = make_learner("1nn").fit(np.vstack([X, XC]), np.concatenate([Y, YC]))
    assert (naive.predict(X[NOISY]) == 1).all()
    res = unlearn(make_learner("1nn"), X, Y, XC, YC, flavour="metric")
    assert (res.model.predict(X[NOISY]) == 0).all()


def test_blamed_samples_per_learner():
    knn = make_learner("3nn").fit(X, Y)
    assert blamed_samples(knn, X, Y, XC[0], 0).tolist() == NOISY        # the two wrong votes
    tree = make_learner("tree").fit(X, Y)
    leaf = tree.apply(X)
    blamed = blamed_samples(tree, X, Y, XC[-1], 0)                       # the gap correction
    assert set(blamed.tolist()) == set(np.flatnonzero((leaf == tree.apply(XC[-1:])[0]) & (Y != 0)))
    assert EDGE in blamed.tolist()
    svm = SVC(kernel="rbf", C=100.0, gamma=1.0).fit(X, Y)
    sv = blamed_samples(svm, X, Y, XC[0], 0, svm_blamed=2)
    assert len(sv) == 2 and set(sv.tolist()) <= set(svm.support_.tolist())
    assert (Y[sv] == 1).all() and NOISY[0] in sv.tolist()
    assert len(blamed_samples(svm, X, Y, XC[0], 0, svm_blamed=1)) == 1
    # a correctly classified corrective sample blames nothing
    res = unlearn(make_learner("1nn"), X, Y, np.array([[4.5, 0.5]]), np.array([0]))
    assert res.removed.size == 0 and res.blamed.size == 0


def test_svm_gamma_matches_scikit_learn():
    Xi, yi = load_iris(return_X_y=True)
    for gamma in ("scale", "auto", 0.3):
        model = SVC(gamma=gamma).fit(Xi, yi)
        assert svm_gamma(model, Xi) == pytest.approx(model._gamma)


def test_metric_first_sphere_strength_in_numbers():
    """A blamed sample inside the first sphere is kept when at least mu other samples of its
    label are inside too, removed when fewer."""
    c = np.array([0.0, 0.0])
    base = [(1.0, 0.0)]                                 # the nearest class-0 sample: R = 1
    cluster = [(0.1, 0.0), (0.0, 0.1), (-0.1, 0.0)]     # label 1, all within alpha*R = 0.5
    Xs = np.array(base + cluster)
    ys = np.array([0, 1, 1, 1])
    blamed = [np.array([1])]
    assert metric_noise(Xs, ys, c[None], np.array([0]), blamed).tolist() == []        # 2 others
    assert metric_noise(Xs[:3], ys[:3], c[None], np.array([0]), blamed).tolist() == [1]  # 1 other
    assert metric_noise(Xs, ys, c[None], np.array([0]), blamed,
                        UnlearningParams(mu=3)).tolist() == [1]
    # outside the first sphere (alpha = 0.05) and not alone in the second: kept
    assert metric_noise(Xs, ys, c[None], np.array([0]), blamed,
                        UnlearningParams(alpha=0.05)).tolist() == []


def test_metric_second_sphere_removes_a_lone_point_only():
    c = np.array([[0.0, 0.0]])
    Xs = np.array([(1.0, 0.0), (0.7, 0.0)])          # R = 1; blamed point at 0.7 > alpha*R
    ys = np.array([0, 1])
    blamed = [np.array([1])]
    assert metric_noise(Xs, ys, c, np.array([0]), blamed).tolist() == [1]
    # a second sample inside (alpha + beta) * R: no longer alone, kept
    Xs2 = np.vstack([Xs, [(0.0, 0.8)]])
    assert metric_noise(Xs2, np.array([0, 1, 2]), c, np.array([0]), blamed).tolist() == []
    # beta = 0: the second sphere is the first, which holds nothing: kept
    assert metric_noise(Xs, ys, c, np.array([0]), blamed,
                        UnlearningParams(beta=0.0)).tolist() == []


def test_metric_without_the_corrective_class_in_s():
    """R is infinite: every sample is in the first sphere, so only strength in numbers decides."""
    c = np.array([[0.0, 0.0]])
    Xs = np.array([(1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (9.0, 0.0)])
    ys = np.array([1, 1, 1, 2])
    assert metric_noise(Xs, ys, c, np.array([0]), [np.array([0])]).tolist() == []
    assert metric_noise(Xs, ys, c, np.array([0]), [np.array([3])]).tolist() == [3]


def test_nonmetric_threshold():
    """1-NN: the noisy point's nearest other sample is a correction (support 0 <= 1 - 0.9);
    with threshold 0 every blamed point with support <= 1 goes, the edge point included."""
    res = unlearn(make_learner("1nn"), X, Y, XC, YC, flavour="non-metric")
    assert set(res.removed.tolist()) == set(NOISY)
    everything = unlearn(make_learner("1nn"), X, Y, XC, YC, flavour="non-metric",
                         params=UnlearningParams(threshold=0.0))
    assert EDGE in everything.removed.tolist()


def test_label_support_svm_contests_agree_with_predict():
    Xi, yi = load_iris(return_X_y=True)
    model = make_learner("svm").fit(Xi, yi)
    for x in Xi[::7]:
        support = [label_support(model, x, k) for k in model.classes_]
        assert model.classes_[int(np.argmax(support))] == model.predict([x])[0]
        assert all(s in (0.0, 0.5, 1.0) for s in support)
    binary = make_learner("svm").fit(X, Y)
    for x in X:
        assert label_support(binary, x, binary.predict([x])[0]) == 1.0
    assert label_support(make_learner("1nn").fit(X, Y), X[0], 7) == 0.0     # unknown label
    with pytest.raises(ValueError):
        label_support(SVC().fit(Xi, yi), Xi[0], 0)                       # "ovr" decisions


def test_unknown_flavour_and_learner():
    with pytest.raises(ValueError):
        unlearn(make_learner("1nn"), X, Y, XC, YC, flavour="magic")
    with pytest.raises(ValueError):
        make_learner("nb")
