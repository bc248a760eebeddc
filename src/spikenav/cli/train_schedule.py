"""``spikenav train --world aldrich --schedule DIR``: the authors' recovered schedule replayed in the twin."""

from __future__ import annotations

import json

import numpy as np

from spikenav.cli.main import print_json
from spikenav.cli.progress import progress_bar
from spikenav.core.errors import SpikenavError


def add_arguments(p) -> None:
    """Add the ``--schedule`` options (replaying the authors' recovered schedule) to the train parser ``p``."""
    p.add_argument(
        "--schedule",
        metavar="DIR",
        default=None,
        help="replay the authors' training schedule recovered from DIR (wps/ of wp_N.pkl) in the Aldrich "
        "twin (--world aldrich), fitted to the last snapshot without one fold of the waypoints at a "
        "time, and score the learned layers on the held-back fold",
    )
    p.add_argument(
        "--replan",
        action="store_true",
        help="with --schedule: plan each trial's start and goal with the SWP on the network learned so far "
        "(default: drive the recovered path exactly)",
    )
    p.add_argument("--folds", type=int, default=3, metavar="K", help="with --schedule: waypoint folds (default 3)")
    p.add_argument(
        "--twin-target",
        choices=("implied", "learned"),
        default="implied",
        help="with --schedule: fit the twin to the leg costs the snapshots imply (default) or to wp_350's delays",
    )
    p.add_argument(
        "--node-means",
        action="store_true",
        help="with --schedule: fit the twin to the mean costs into each waypoint, as for a learner that moves "
        "every delay into a waypoint (default: each driven edge's costs, with the grade the current's "
        "asymmetry implies)",
    )


def run_schedule(args, rule: str) -> int:
    """Run `spikenav train --schedule DIR` with E-prop rule ``rule``; returns the exit code.

    Raises
    ------
    SpikenavError
        If ``--world`` is not ``aldrich``, ``--resume`` is given or ``--out`` is not empty.
    """
    from spikenav._util.atomic import write_text_atomic
    from spikenav._util.jsonio import json_default
    from spikenav._util.outpath import check_output
    from spikenav.core.layers import STANDARD_LAYERS
    from spikenav.paper.leg_predictability import held_back_guesses, leg_predictability
    from spikenav.paper.training_replay import cross_validated_replay, load_schedule, waypoint_folds
    from spikenav.worlds.aldrich.fit import driven_edges

    if args.world != "aldrich":
        raise SpikenavError(
            f"--schedule replays the authors' trials in the Aldrich twin: use --world aldrich, not {args.world}"
        )
    if args.resume:
        raise SpikenavError("--schedule runs a replay from the start; not with --resume")
    out = check_output(args.out, inputs=[args.schedule], kind="dir")
    if out.exists() and any(out.iterdir()):
        raise SpikenavError(f"{out} is not empty; choose another --out")
    legs: list = []
    schedule = load_schedule(args.schedule, legs=legs)
    total = args.folds * len(schedule[0])
    with progress_bar("replaying", total, enabled=not args.json) as update:
        res = cross_validated_replay(
            schedule,
            seed=args.seed or 0,
            folds=args.folds,
            rule=rule,
            replan=args.replan,
            keep_models=True,
            on_step=lambda f, n: update(),
            target=args.twin_target,
            per_edge=not args.node_means,
        )
    models = res.pop("models")
    graph = models[0].graph
    res["leg_predictability"] = leg_predictability(legs, graph)
    last = schedule[1]
    learned = {k: np.asarray(last.layers[k], dtype=np.float64) for k in STANDARD_LAYERS}
    scored = driven_edges(learned)
    parts = waypoint_folds(graph.n_nodes, args.folds, args.seed or 0)
    res["held_back_guesses"] = held_back_guesses(legs, graph, learned, scored, parts)
    out.mkdir(parents=True, exist_ok=True)
    models[0].save(out / "learned.npz")
    models[0].fill_unlearned().save(out / "model.npz")
    write_text_atomic(out / "replay.json", json.dumps(res, indent=1, default=json_default, allow_nan=True) + "\n")
    if args.json:
        print_json(res)
        return 0
    _print_result(res, rule, out)
    return 0


def _print_result(res: dict, rule: str, out) -> None:
    """The replay's figures as text: layer r, the legs' predictability, the guesses, Table II."""
    from spikenav.paper.leg_predictability import GUESSES, KINDS

    print(
        f"replayed {res['trials']} trials x {res['folds']} folds (seed {res['seed']}, rule {rule}, "
        f"{'replanned' if res['replan'] else 'recovered paths'}, twin fitted to the {res['target']} costs{'' if res['per_edge'] else ', node means'}); scored on the {res['authors_driven_edges']} "
        "edges the authors drove"
    )
    print("layer      fitted r  held-back r  (held-back edges)")
    for k, v in res["r"].items():
        print(f"{k:<9} {v['fitted']:9.3f} {v['held_back']:12.3f}  ({v['n_held_back']})")
    print("the authors' legs: a leg's cost predicted by another leg (Pearson r), per kind")
    print("layer     " + "  ".join(f"{k:>13}" for k in KINDS))
    for k, v in res["leg_predictability"].items():
        print(f"{k:<9} " + "  ".join(f"{v[kind]['r']:13.3f}" for kind in KINDS))
    print("held-back r with no simulator: the authors' rates on leg costs guessed from the other folds")
    print("layer     " + "  ".join(f"{k:>12}" for k in GUESSES))
    for k, v in res["held_back_guesses"].items():
        print(f"{k:<9} " + "  ".join(f"{v[g]:12.3f}" for g in GUESSES))
    t2 = res["per_fold"][0].get("table2")
    if t2:
        print("Table II on fold 0's map, filled in (before the fill-in) vs the paper:")
        for k, row in t2["filled_in"].items():
            b = t2["before_fill_in"][k]
            print(
                f"  {k:<8} length {row['length_m']:6.2f} ({b['length_m']:6.2f}) paper {row['paper']['length_m']:6.2f}; "
                f"cost {row['normalized_cost']:6.2f} ({b['normalized_cost']:6.2f}) paper "
                f"{row['paper']['normalized_cost']:6.2f}"
            )
    print(
        f"model (fold 0, filled in): {out / 'model.npz'}; before the fill-in: {out / 'learned.npz'}; "
        f"figures: {out / 'replay.json'}"
    )
