"""The simulated world is as hard as the paper's where the paper says it is hard.

A quick version of the paper's experiment: a small recurrent network (the paper's GRU -> GRU -> softmax, fewer
units) on 21 MFCC of the loudest 625 ms of each shake, trained on two hand-overs of each capsule (0 and 90
degrees, 1 Hz) and tested on a third. The paper's Table I has rice at 1.00 and sugar, gravel, herbs and sand
as its four hardest materials; the materials here are those four, rice, and the two each is confused with
(glass for gravel, and the fine fills among themselves). Scored by the mean probability the network gives the
true material of the held-out clips (steadier than accuracy on a few clips): sugar, sand and gravel must each be
below rice's, so it fails on a simulator in which any of them is as distinct a sound as rice.

Herbs are not among them: simulator 4 still hears them nearly as well as rice (0.94 against 0.99 on the paper's
protocol, 15 splits), and here they score 0.94 against rice's 0.91 on one machine and below rice on another, as
MuJoCo's chaotic contacts give each machine its own clips. A known miss of the simulator, not asserted either way.
"""

import numpy as np
import pytest
import torch
from simclips import make_sim_clips

from classifiers.clips import featurize
from classifiers.features import FeatureSettings
from classifiers.train_paper import predict_paper, train_paper
from nico_shake_env.capsules import MATERIALS

HARD = ("sugar", "sand", "gravel")
CHOSEN = ("glass", "gravel", "herbs", "rice", "sand", "sugar")


@pytest.fixture(scope="module")
def scores():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the same result on every machine
    try:
        ids = [f"{m}-{k}" for m in CHOSEN for k in (1, 2, 3)]
        clips = make_sim_clips(ids, handovers=3, shakes=4, seed=5)
        settings = FeatureSettings(sample_rate=48000, n_mfcc=21)
        feats = featurize(clips, settings)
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
    finally:
        torch.set_num_threads(threads)


def test_the_papers_hard_materials_are_harder_than_rice(scores):
    print({m: round(s, 2) for m, s in scores.items()})
    assert scores["rice"] > 0.5  # the network learned something
    for material in HARD:
        assert scores[material] < scores["rice"], f"{material} ({scores[material]:.2f}) is as easy as rice " \
                                                  f"({scores['rice']:.2f})"
