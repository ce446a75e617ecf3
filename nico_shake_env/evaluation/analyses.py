"""What the benchmark's episodes say: the rules chosen on the agent's data (:func:`choose_rules`), the learned policy's
paired differences against every baseline (:func:`paired`) and the verdict on them, what choosing the movement
could add (:func:`movement_headroom`) and what knowing the fill is worth (:func:`fill_oracle`), gathered in one
benchmark's result by :func:`analyse`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from policies import Episode, FillRulePolicy, InfoGainPolicy, fit_confusions, rollout

from ..stats import paired_bootstrap
from .baselines import (
    COST,
    TRUTH,
    condition_edges,
    condition_key,
    condition_range,
    condition_rules,
    fill_rules,
    one_movement,
    rules,
)
from .play import episode_plan, play, replay_env

__all__ = ["BIN_COUNTS", "BIN_TOLERANCE", "analyse", "bin_of", "choose_bins", "choose_rules", "fill_oracle",
           "movement_headroom", "paired", "verdict"]

BIN_COUNTS = (1, 2, 4, 8, 16)  # the rule per condition's bins tried
BIN_TOLERANCE = 0.005  # bins are fine enough when twice as many change the validation return by less than this


def _mean_return(episodes: list[Episode], material: str | None = None) -> float:
    """Mean return of ``episodes`` (of ``material``'s only, if given)."""
    return float(np.mean([e.ret for e in episodes if material is None or e.material == material]))


def _choose_fill(runs: dict[str, list[Episode]]) -> dict:
    """On ``runs``' episodes of the one-movement rules: the rule of highest mean return (the opening) and each
    material's rule of highest mean return there."""
    materials = sorted({e.material for r in runs.values() for e in r})
    return {"opening": max(runs, key=lambda n: _mean_return(runs[n])),
            "by_material": {m: max(runs, key=lambda n: _mean_return(runs[n], m)) for m in materials}}


def bin_of(values, edges: list[float]) -> np.ndarray:
    """Each condition value's bin (int (n,)) among the bins ``edges`` (inner edges) cut, as
    :class:`~policies.ConditionRulePolicy` bins an episode's."""
    return np.searchsorted(np.asarray(edges, dtype=float), values, side="right")


def _bin_returns(runs: dict[str, list[Episode]], key: str, edges: list[float], mask: np.ndarray,
                 spread: tuple[float, float] | None) -> np.ndarray:
    """The mean return (rules, bins) of each rule of ``runs`` (episodes of the one-movement rules) in each bin of
    the condition ``key`` that ``edges`` cut, over the episodes ``mask`` selects.

    The cost per second is priced, not counted: these rules do not read it, so an episode's return at any cost is
    known, ``answer - cost * seconds``, and every episode prices each bin at its mean cost (``spread``: the costs'
    range, log-uniform as the env draws them; choosing on each bin's own few episodes would choose on noise). Any
    other condition (the room's level) changes what is heard: a bin's rule is scored on the episodes in it, and an
    empty bin on all of ``mask``'s."""
    names = list(runs)
    rets = np.array([[e.ret for e in runs[n]] for n in names])  # (rules, episodes)
    if key == COST:
        seconds = np.array([[e.seconds for e in runs[n]] for n in names])
        answers = rets + seconds * [[e.cost_per_second for e in runs[n]] for n in names]
        bounds = np.log10([spread[0], *edges, spread[1]])
        costs = [(10 ** hi - 10 ** lo) / ((hi - lo) * np.log(10)) if hi > lo else 10 ** lo  # a log-uniform's mean
                 for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]
        return np.stack([answers[:, mask].mean(axis=1) - c * seconds[:, mask].mean(axis=1) for c in costs], axis=1)
    bins = bin_of([getattr(e, key) for e in runs[names[0]]], edges)
    return np.stack([rets[:, mask & (bins == b) if np.any(mask & (bins == b)) else mask].mean(axis=1)
                     for b in range(len(edges) + 1)], axis=1)


def _choose_bins(runs: dict[str, list[Episode]], key: str, edges: list[float],
                 spread: tuple[float, float] | None = None) -> tuple[list[str], dict]:
    """On ``runs``' episodes of the one-movement rules: per bin of the condition ``key`` the rule of highest mean
    return there (:func:`_bin_returns`), and per material and bin the same: (by_bin, by_material_bin)."""
    names = list(runs)
    materials = np.array([e.material for e in runs[names[0]]])

    def best(mask: np.ndarray) -> list[str]:
        return [names[i] for i in np.argmax(_bin_returns(runs, key, edges, mask, spread), axis=0)]

    return best(np.ones(len(materials), dtype=bool)), {m: best(materials == m) for m in sorted(set(materials))}


def _bins_return(runs: dict[str, list[Episode]], by_bin: list[str], key: str, edges: list[float]) -> float:
    """The mean return of playing each episode of ``runs`` with its bin's rule of ``by_bin``."""
    bins = bin_of([getattr(e, key) for e in next(iter(runs.values()))], edges)
    return float(np.mean([runs[by_bin[b]][i].ret for i, b in enumerate(bins)]))


def _spread(env, key: str) -> tuple[float, float] | None:
    """The range :func:`_bin_returns` prices condition ``key`` over: the costs' on ``env``; None for a condition
    that is counted."""
    return condition_range(env) if key == COST else None


def _edges(env, key: str, bins: int, runs: dict[str, list[Episode]]) -> list[float]:
    """:func:`~.baselines.condition_edges` of ``key`` over the values ``runs``' episodes hold."""
    return condition_edges(env, key, bins, [getattr(e, key) for e in next(iter(runs.values()))])


def choose_bins(env, agent_runs: dict[str, list[Episode]], validation_runs: dict[str, list[Episode]]) -> dict:
    """The rule per observed condition: bins of :data:`BIN_COUNTS`, each count's rules chosen on ``agent_runs``
    and scored on ``validation_runs`` (the one-movement rules' episodes there); the count chosen is the first whose
    halving (twice the bins) changes the validation return by less than :data:`BIN_TOLERANCE`. Returns
    ``{"key", "bins", "edges", "by_bin", "by_material_bin", "validation_return": {bins: return}}``, and where the
    condition is heard, not set (the room's level), ``"truth"``: the same bins of the truth behind it
    (:data:`~.baselines.TRUTH`, the noise gain) and each material's rule per bin of it, which the noise oracle
    plays."""
    key = condition_key(env)
    spread = _spread(env, key)
    scores, choices = {}, {}
    for n in BIN_COUNTS:
        edges = _edges(env, key, n, agent_runs)
        choices[n] = (edges, *_choose_bins(agent_runs, key, edges, spread))
        scores[n] = _bins_return(validation_runs, choices[n][1], key, edges)
    halved = zip(BIN_COUNTS[:-1], BIN_COUNTS[1:], strict=True)
    n = next((n for n, m in halved if abs(scores[m] - scores[n]) < BIN_TOLERANCE), BIN_COUNTS[-1])
    edges, by_bin, by_material_bin = choices[n]
    out = {"key": key, "bins": n, "edges": edges, "by_bin": by_bin, "by_material_bin": by_material_bin,
           "validation_return": {str(k): v for k, v in scores.items()}}
    if key in TRUTH:
        truth_edges = _edges(env, TRUTH[key], n, agent_runs)
        out["truth"] = {"key": TRUTH[key], "edges": truth_edges,
                        "by_material_bin": _choose_bins(agent_runs, TRUTH[key], truth_edges)[1]}
    return out


def choose_rules(agent_data: Path, task: dict, *, noise_gain: float = 0.0, capsules=None, episodes: int = 4,
                 seed: int = 1, validation_data: Path | None = None) -> tuple[dict, dict]:
    """On the agent's training data: the information-gain confusions ({(angle, freq): (K, K)}), and the rule of
    highest mean return there, ``{"name", "chosen_on": "agent-train", "mean_return_there", "opening",
    "by_material", "conditions"}``: ``opening`` is the one-movement rule of highest return there and ``by_material``
    each material's (the rule per fill heard plays them, :func:`fill_oracle` gives each material's episodes to its
    rule); on a task whose condition changes (:func:`~.baselines.condition_key`), ``conditions`` is the rule per
    condition of :func:`choose_bins`, its bins counted on ``validation_data`` (else None).

    The information-gain rule's, the rule per fill's and the rule per condition's returns there are cross-fitted:
    each hand-over's episodes are played with the confusions, or the rules, chosen on the other hand-overs, as the
    benchmark plays them on grasps they were never chosen on (fitted and scored on the same episodes, they would be
    chosen for having learnt their answers). Agent data of one hand-over per capsule leave them out of the choice.
    """
    env = replay_env(agent_data, noise_gain=noise_gain, capsules=capsules, **task)
    plan = episode_plan(env, episodes, seed)
    confusions = fit_confusions(env, plan)
    policies = rules(env, confusions)
    one = one_movement(policies)
    runs = play(env, [p for p in policies if not isinstance(p, InfoGainPolicy)], plan)
    one_runs = {p.name: runs[p.name] for p in one}
    fill = _choose_fill(one_runs)
    conditions = None
    if condition_key(env) is not None:
        if validation_data is None:
            raise ValueError("this task's condition changes from episode to episode: give validation_data, where the "
                             "rule per condition's bins are counted")
        val_env = replay_env(validation_data, noise_gain=noise_gain, capsules=capsules, **task)
        val_runs = play(val_env, one_movement(rules(val_env, confusions)), episode_plan(val_env, episodes, seed))
        val_env.close()
        conditions = choose_bins(env, one_runs, val_runs)
    folds = sorted({h for _, h, _ in plan})
    if len(folds) > 1:  # with one hand-over per capsule they cannot be scored on grasps they were not chosen on
        crossed, heard, binned = [], [], []
        for h in folds:
            fold = [e for e in plan if e[1] == h]
            crossed += rollout(InfoGainPolicy(env, fit_confusions(env, [e for e in plan if e[1] != h])), env, fold)
            others = {p.name: [e for e in runs[p.name] if e.handover != h] for p in one}
            heard += rollout(fill_rules(one, _choose_fill(others)), env, fold)
            if conditions is not None:
                key, edges = conditions["key"], conditions["edges"]
                by_bin = _choose_bins(others, key, edges, _spread(env, key))[0]
                binned += rollout(condition_rules(one, key, edges, by_bin), env, fold)
        runs[InfoGainPolicy.name], runs[FillRulePolicy.name] = crossed, heard
        if conditions is not None:
            runs[condition_rules(one, conditions["key"], conditions["edges"], conditions["by_bin"]).name] = binned
    env.close()
    best = max(runs, key=lambda n: _mean_return(runs[n]))
    return confusions, {"name": best, "chosen_on": "agent-train", "mean_return_there": _mean_return(runs[best]),
                        **fill, "conditions": conditions}


def paired(runs: dict[str, list[Episode]], of: str = "learned") -> dict[str, dict]:
    """For policy ``of`` against every other: mean difference of return and of accuracy on the same episodes,
    with paired bootstrap 95 % intervals over whole hand-overs, stratified by capsule."""
    mine = runs[of]
    groups = [(e.capsule, e.handover if e.handover is not None else e.seed) for e in mine]
    strata = [e.capsule for e in mine]
    out = {}
    for name, theirs in runs.items():
        if name == of:
            continue
        if [(e.capsule, e.handover, e.seed) for e in theirs] != [(e.capsule, e.handover, e.seed) for e in mine]:
            raise ValueError(f"{name} and {of} did not play the same episodes: no paired comparison")
        ret, ret_ci = paired_bootstrap([a.ret - b.ret for a, b in zip(mine, theirs, strict=True)], groups, strata)
        acc, acc_ci = paired_bootstrap([float(a.correct) - float(b.correct) for a, b in zip(mine, theirs, strict=True)],
                                       groups, strata)
        out[name] = {"return_diff": ret, "return_diff_ci95": list(ret_ci), "accuracy_diff": acc,
                     "accuracy_diff_ci95": list(acc_ci)}
    return out


def verdict(rows: dict, paired_rows: dict, best_rule: str) -> dict:
    """The claim: the learned policy's mean return is above every baseline's point estimate (the hindsight-best
    rule included), and its paired interval against the best rule chosen on the agent's data is above 0."""
    if "learned" not in rows:
        return {}
    learned = rows["learned"]["mean_return"]
    hindsight = max((n for n in rows if n != "learned"), key=lambda n: rows[n]["mean_return"])
    lo, hi = paired_rows[best_rule]["return_diff_ci95"]
    above_all = all(learned > r["mean_return"] for n, r in rows.items() if n != "learned")
    return {"learned_mean_return": learned, "best_rule": best_rule,
            "best_rule_mean_return": rows[best_rule]["mean_return"], "hindsight_best": hindsight,
            "hindsight_best_mean_return": rows[hindsight]["mean_return"],
            "return_diff_vs_best_rule_ci95": [lo, hi], "above_every_baseline": above_all,
            "paired_interval_above_0": lo > 0, "holds": bool(above_all and lo > 0)}


def movement_headroom(rows: dict) -> dict[str, dict]:
    """What choosing the movement could add, per shake count n of the fixed rules: ``best_movement``, the
    accuracy of the best single movement, and ``material_oracle``, that of shaking every material at its own
    best movement (the mean over materials of each one's best per-material accuracy). The oracle knows the
    answer, so its gap over the best movement is what picking one movement per fill could gain in accuracy with
    n shakes (a policy that mixes movements may combine more); it is measured on the rows given, not used to
    choose anything."""
    by_n: dict[str, list[dict]] = {}
    for name, row in rows.items():
        if row["kind"] == "fixed":
            by_n.setdefault(name.split("@")[0].removeprefix("fixed-"), []).append(row["per_material_accuracy"])
    out = {}
    for n, tables in sorted(by_n.items(), key=lambda kv: int(kv[0])):
        materials = list(tables[0])
        best = max(float(np.mean(list(t.values()))) for t in tables)
        oracle = float(np.mean([max(t[m] for t in tables) for m in materials]))
        out[n] = {"best_movement": best, "material_oracle": oracle, "gap": oracle - best}
    return out


def fill_oracle(runs: dict[str, list[Episode]], best_rule: dict) -> dict:
    """What knowing the fill is worth to the rules: ``best_rule``'s mean return on ``runs``' episodes against the
    ``fill_oracle``'s, which plays every material's episodes with the rule of highest return on that material on
    the agent's data (``best_rule["by_material"]``, chosen by :func:`choose_rules`). It knows the answer, so its
    gap over the best rule is about what shaking each fill its own way can add, for a policy that knew the fill
    after its first shake; the returns of the rule per fill heard (``fill-rules``, which takes the fill from its
    first shake) and of the learned policy are shown beside them."""
    oracle = [e for m, rule in best_rule["by_material"].items() for e in runs[rule] if e.material == m]
    out = {"best_rule": _mean_return(runs[best_rule["name"]]), "fill_oracle": _mean_return(oracle)}
    out["gap"] = out["fill_oracle"] - out["best_rule"]
    for name in (FillRulePolicy.name, "learned"):
        if name in runs:
            out[name] = _mean_return(runs[name])
    return out


def analyse(rows: dict, runs: dict[str, list[Episode]], plan, best_rule: dict, *, learned: str | None = None,
            **context) -> tuple[dict, dict[str, list[Episode]]]:
    """The result of one benchmark: every rule's row, the movement headroom and the fill oracle, and for the model
    ``learned`` (named "learned" in it) its row, its paired differences against every rule and the verdict;
    ``context`` is kept in it as given. Returns (result, the episodes of its policies by name)."""
    kept = {n: r for n, r in rows.items() if r["kind"] != "learned" or n == learned}
    kept_runs = {n: runs[n] for n in kept}
    if learned is not None:
        kept["learned"], kept_runs["learned"] = kept.pop(learned), kept_runs.pop(learned)
    result = {"policies": kept, "schedule": [list(p) for p in plan], **context, "best_rule": best_rule,
              "movement_headroom": movement_headroom(kept)}
    if learned is not None:
        result["paired"] = paired(kept_runs)
        result["verdict"] = verdict(kept, result["paired"], best_rule["name"])
    result["fill_oracle"] = fill_oracle(kept_runs, best_rule)
    return result, kept_runs
