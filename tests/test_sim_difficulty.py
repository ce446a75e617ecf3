"""The simulated world is as hard as the paper's where the paper says it is hard.

A quick version of the paper's experiment: a small recurrent network (the paper's GRU -> GRU -> softmax, fewer
units) on 21 MFCC of the loudest 625 ms of each shake, trained on two hand-overs of each capsule (0 and 90
degrees, 1 Hz) and tested on a third. The paper's Table I has rice at 1.00 and sugar, gravel, herbs and sand
as its four hardest materials; the materials here are those four, rice, and the two each is confused with
(glass for gravel, and the fine fills among themselves). Scored by the mean probability the network gives the
true material of the held-out clips (steadier than accuracy on a few clips): sugar, sand and gravel must each be
below rice's, so it fails on a simulator in which any of them is as distinct a sound as rice.

One run's network depends on its clips, which MuJoCo's chaotic contacts make differ from machine to machine, and
rice's lead over gravel moves by about 0.1 from run to run: the test pools independent runs (new clips, a new
network), rice and each hard material paired within a run, and so takes minutes (``-m slow``). Herbs are not
asserted: rice's lead over them ranges from 0.05 to 0.6 between runs, too wide to clear 0 by 3 standard errors.
"""

import numpy as np
import pytest
import torch
from physics_stats import assert_exceeds, paired
from simclips import make_sim_clips

from classifiers.clips import featurize
from classifiers.features import FeatureSettings
from classifiers.train_paper import predict_paper, train_paper
from nico_shake_env.capsules import MATERIALS

HARD = ("sugar", "sand", "gravel")
CHOSEN = ("glass", "gravel", "herbs", "rice", "sand", "sugar")
RUNS = (5, 6, 7, 8, 9)  # the seeds of the pooled runs


def _run(seed: int) -> dict[str, float]:
    """Simulate three hand-overs of every chosen capsule, train on two, and return each material's score on the
    third."""
    ids = [f"{m}-{k}" for m in CHOSEN for k in (1, 2, 3)]
    clips = make_sim_clips(ids, handovers=3, shakes=4, seed=seed)
    feats = featurize(clips, FeatureSettings(sample_rate=48000, n_mfcc=21))
    labels = np.array([CHOSEN.index(MATERIALS[c.material]) for c in clips])
    handover = np.array([int(c.group.rsplit("/h", 1)[1]) for c in clips])
    train, val, test = (np.flatnonzero(handover == h) for h in (0, 1, 2))
    train = np.concatenate([train, val[::2]])  # two hand-overs' worth of training, the rest validates
    val = val[1::2]
    model, _ = train_paper([feats[i] for i in train], labels[train], [feats[i] for i in val], labels[val],
                           hidden=(96, 48), n_classes=len(CHOSEN), max_epochs=40, patience=4, seed=0)
    prob = predict_paper(model, [feats[i] for i in test])
    truth = prob[np.arange(len(test)), labels[test]]
    return {m: float(truth[labels[test] == k].mean()) for k, m in enumerate(CHOSEN)}


@pytest.fixture(scope="module")
def runs():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the same network from the same clips on every machine
    try:
        scores = [_run(seed) for seed in RUNS]
    finally:
        torch.set_num_threads(threads)
    print([{m: round(s, 2) for m, s in run.items()} for run in scores])
    return scores


@pytest.mark.slow
@pytest.mark.physics
@pytest.mark.parametrize("material", HARD)
def test_the_papers_hard_materials_are_harder_than_rice(runs, material):
    """Bound: rice's score minus ``material``'s is above 0 (the paper's sign), over the pooled runs."""
    rice = [run["rice"] for run in runs]
    assert np.mean(rice) > 0.5  # the network learned something
    assert_exceeds(paired(rice, [run[material] for run in runs]), f"rice - {material}")
