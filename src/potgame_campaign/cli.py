"""``potgame campaign``: run a randomized closed-loop safety campaign, or replay an episode.

Usage::

    python -m potgame_campaign PRESET.yaml [--episodes N] [--seed S]
        [--workers K | --scheduler tcp://HOST:PORT] [--out DIR] [--resume]
    python -m potgame_campaign replay OUT/episodes.jsonl --episode K [--plot PNG]
        [--ros [--ros-out DIR] [--domain-id D]]

Output folder (default ``out/campaign/<preset name>``):

- ``campaign.json``: the validated preset (with the base scenario's text),
  seed and episode count: what ``--resume`` and ``replay`` read;
- ``episodes.jsonl``: one outcome per line, appended as episodes finish (in
  completion order; see :mod:`potgame_campaign.episode`);
- ``timing.jsonl``: wall-clock facts per episode (wall time, solve times);
- ``tracks/episode_NNNNN.npz``: the sampled paths;
- ``summary.json``, ``clearance_hist.png``, ``outcomes_per_family.png``,
  ``solve_time_cdf.png``, ``gallery/episode_NNNNN.png`` (the worst episodes).

``replay`` re-runs one episode from its seed in lockstep, or with ``--ros``
through the real ``sim_node`` + ``planner_node`` over DDS
(:mod:`potgame_campaign.ros.replay`, loaded by name only then, so that the
rest of the campaign needs no ROS), and prints the replayed and the stored
outcome as one JSON line.

Exit status: 0 done without safety failures; 1 some episode collided,
crashed or broke the rod (or an episode raised); 2 bad input (preset, output
folder, scheduler address; nothing is written then); 130 interrupted
(finished episodes are kept: rerun with ``--resume``).

:func:`main` takes ``argv`` so that the ``potgame`` CLI can delegate
``potgame campaign ...`` to it.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import List, Optional

EXIT_OK, EXIT_SAFETY, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
PROG = "potgame campaign"


class InputError(Exception):
    """Bad command-line input (one line; exit 2)."""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Randomized closed-loop safety "
                                "campaign (simulator + receding planner in lockstep, on Dask).")
    p.add_argument("preset", help="campaign preset YAML (e.g. config/campaigns/people.yaml)")
    p.add_argument("--episodes", type=int, help="number of episodes (default: the preset's)")
    p.add_argument("--seed", type=int, help="campaign seed (default: the preset's)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="LocalCluster worker processes "
                   "(default: one per core)")
    g.add_argument("--scheduler", help="attach to a running Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--out", help="output folder (default out/campaign/<preset name>)")
    p.add_argument("--resume", action="store_true",
                   help="skip episodes already in OUT/episodes.jsonl")
    return p


def _replay_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=f"{PROG} replay", description="Re-run one episode of "
                                "a campaign in lockstep, or through the ROS nodes (--ros).")
    p.add_argument("episodes_jsonl", help="OUT/episodes.jsonl of a campaign")
    p.add_argument("--episode", type=int, required=True, help="episode index")
    p.add_argument("--plot", help="write the top-view paths to this PNG")
    p.add_argument("--ros", action="store_true", help="fly it through sim_node + planner_node "
                   "(+ guardian_node) over DDS, in real time")
    p.add_argument("--ros-out", help="--ros: the run's folder (scenario, human paths, node "
                   "logs, demo.mcap; default OUT/ros_replay/episode_NNNNN)")
    p.add_argument("--domain-id", type=int, help="--ros: ROS_DOMAIN_ID (default: the demo "
                   "runner's, 60 + pid %% 40)")
    return p


ROS_REPLAY = "potgame_campaign.ros.replay"
"""The ROS layer of ``replay --ros``, imported by name only when asked for."""

OUTCOME_KEYS = ("family", "arrived", "arrival_time_s", "end", "collision", "crashed",
                "rod_broke", "clearance", "min_clearance_margin_m", "deadline_misses", "modes")
"""What ``replay`` prints of the replayed and the stored outcome."""
SAME_OUTCOME_KEYS = ("arrived", "collision", "crashed")


class _ArgError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):           # one line, exit 2, no usage dump
        raise _ArgError(message)


def _parse(parser_factory, argv):
    p = parser_factory()
    p.__class__ = _Parser
    return p.parse_args(argv)


def _read_jsonl(path: Path, repair: bool = False) -> List[dict]:
    """Lines of a JSONL file; a torn last line (interrupted write) is dropped."""
    if not path.exists():
        return []
    lines = path.read_text().splitlines(keepends=True)
    out, good = [], 0
    for k, line in enumerate(lines):
        try:
            out.append(json.loads(line))
            good += len(line)
        except json.JSONDecodeError:
            if k != len(lines) - 1:
                raise InputError(f"{path}: line {k + 1} is not JSON")
    if repair and good != sum(len(x) for x in lines):
        with open(path, "r+") as f:
            f.truncate(good)
    return out


def _check_positive(name, value):
    if value is not None and value < 1:
        raise InputError(f"--{name}: must be >= 1, got {value}")


def run(args) -> int:
    from .preset import PresetError, load_preset
    _check_positive("episodes", args.episodes)
    _check_positive("workers", args.workers)
    if args.seed is not None and args.seed < 0:
        raise InputError(f"--seed: must be >= 0, got {args.seed}")
    try:
        preset = load_preset(args.preset)
    except PresetError as e:
        raise InputError(f"{args.preset}: {e}") from None
    seed = preset.data["seed"] if args.seed is None else args.seed
    n = preset.data["episodes"] if args.episodes is None else args.episodes
    out = Path(args.out or Path("out", "campaign", Path(args.preset).stem))
    meta = {"preset_file": str(Path(args.preset).resolve()), "seed": seed, "episodes": n,
            "preset": preset.data}
    jsonl = out / "episodes.jsonl"
    done: List[dict] = []
    if args.resume:
        if not (out / "campaign.json").exists():
            raise InputError(f"--resume: {out} holds no campaign (no campaign.json)")
        old = json.loads((out / "campaign.json").read_text())
        if old.get("preset") != preset.data or old.get("seed") != seed:
            raise InputError(f"--resume: {out} was made with another preset or seed")
        done = _read_jsonl(jsonl)
    elif out.exists() and any(out.iterdir()):
        raise InputError(f"--out: {out} is not empty (use --resume or another folder)")
    from .distributed import SchedulerError, client_for
    try:
        ctx = client_for(args.workers, args.scheduler)
        client = ctx.__enter__()
    except SchedulerError as e:
        raise InputError(f"--scheduler: {e}") from None
    try:
        return _run_on(client, preset, meta, out, seed, n, done, args.resume)
    finally:
        ctx.__exit__(None, None, None)


def _run_on(client, preset, meta, out, seed, n, done, resume) -> int:
    from distributed import as_completed
    from tqdm import tqdm

    from .distributed import episode_task
    from .report import save_track
    out.mkdir(parents=True, exist_ok=True)
    (out / "tracks").mkdir(exist_ok=True)
    if resume:
        _read_jsonl(out / "episodes.jsonl", repair=True)
        _read_jsonl(out / "timing.jsonl", repair=True)
    else:
        (out / "campaign.json").write_text(json.dumps(meta, indent=1) + "\n")
    have = {r["index"] for r in done}
    todo = [i for i in range(n) if i not in have]
    data = preset.data
    futures = [client.submit(episode_task, data, seed, i, key=f"episode-{seed}-{i}",
                             pure=False) for i in todo]
    failed = []
    bar = tqdm(total=n, initial=len(have), file=sys.stderr, unit="episode",
               desc="campaign", dynamic_ncols=True)
    try:
        with open(out / "episodes.jsonl", "a") as fe, open(out / "timing.jsonl", "a") as ft:
            for fut in as_completed(futures, loop=client.loop):
                try:
                    record, timing, track = fut.result()
                except Exception as e:       # an episode raised: report it, keep the rest
                    failed.append(f"{fut.key}: {type(e).__name__}: {e}")
                    bar.update(1)
                    continue
                fe.write(json.dumps(record) + "\n")
                fe.flush()
                ft.write(json.dumps(timing) + "\n")
                ft.flush()
                save_track(track, out / "tracks" / f"episode_{record['index']:05d}.npz")
                bar.update(1)
    except KeyboardInterrupt:
        bar.close()
        for f in futures:
            f.cancel()
        print(f"{PROG}: interrupted; finished episodes are in {out} (rerun with --resume)",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    bar.close()
    records = [r for r in _read_jsonl(out / "episodes.jsonl") if r["index"] < n]
    timings = [t for t in _read_jsonl(out / "timing.jsonl") if t["index"] < n]
    summary = finish(out, records, timings, preset.data["gallery"])
    _print_summary(summary, out)
    for line in failed:
        print(f"{PROG}: episode failed: {line}", file=sys.stderr)
    o = summary["overall"]
    unsafe = o["collision"]["count"] + o["crashed"]["count"] + o["rod_broke"]["count"]
    return EXIT_SAFETY if unsafe or failed else EXIT_OK


def finish(out: Path, records: List[dict], timings: List[dict], gallery: int) -> dict:
    """Write ``summary.json``, the plots and the gallery; return the summary."""
    from . import report
    from .stats import rank_worst, summarize
    summary = summarize(records, timings)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    report.clearance_histogram(records, out / "clearance_hist.png")
    report.outcomes_per_family(records, out / "outcomes_per_family.png")
    report.solve_time_cdf([x for t in timings for x in t.get("solve_wall_all_s", [])],
                          out / "solve_time_cdf.png")
    (out / "gallery").mkdir(exist_ok=True)
    for rec in rank_worst(records)[:gallery]:
        track = out / "tracks" / f"episode_{rec['index']:05d}.npz"
        if track.exists():
            report.episode_paths(report.load_track(track), rec,
                                 out / "gallery" / f"episode_{rec['index']:05d}.png")
    return summary


def _fmt_rate(r) -> str:
    lo, hi = r["wilson95"]
    return f"{100 * r['rate']:5.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def _print_summary(summary: dict, out: Path) -> None:
    print(f"episodes: {summary['episodes']}   (rates with Wilson 95 % intervals)")
    print(f"{'family':14s} {'n':>4s}  {'arrived':24s} {'collision':24s}")
    rows = list(summary["per_family"].items()) + [("all", {"episodes": summary["episodes"],
                                                           **summary["overall"]})]
    for fam, r in rows:
        print(f"{fam:14s} {r['episodes']:4d}  {_fmt_rate(r['arrived']):24s} "
              f"{_fmt_rate(r['collision']):24s}")
    print(f"deadline misses: {summary['deadline_misses']} of {summary['cycles']} cycles; "
          f"results in {out}")


def replay(args) -> int:
    from .episode import run_episode
    from .preset import PresetError, preset_from_data
    path = Path(args.episodes_jsonl)
    meta_path = path.parent / "campaign.json"
    if not path.is_file() or not meta_path.is_file():
        raise InputError(f"{path}: need a campaign's episodes.jsonl with campaign.json beside it")
    records = {r["index"]: r for r in _read_jsonl(path)}
    if args.episode not in records:
        raise InputError(f"--episode: {args.episode} is not in {path}")
    stored = records[args.episode]
    meta = json.loads(meta_path.read_text())
    try:
        preset = preset_from_data(meta["preset"])
    except PresetError as e:
        raise InputError(f"{meta_path}: {e}") from None
    if not args.ros and (args.ros_out is not None or args.domain_id is not None):
        raise InputError("--ros-out/--domain-id: only with --ros")
    if args.ros:
        if args.domain_id is not None and not 0 <= args.domain_id <= 101:
            raise InputError(f"--domain-id: must be in 0..101, got {args.domain_id}")
        import importlib
        ros = importlib.import_module(ROS_REPLAY)
        run_dir = Path(args.ros_out or path.parent / "ros_replay" / f"episode_{args.episode:05d}")
        try:
            record = ros.replay_ros(preset, stored["seed"], stored["index"], run_dir,
                                    args.domain_id, Path(args.plot) if args.plot else None,
                                    log=lambda m: print(m, file=sys.stderr, flush=True))
        except ros.DemoError as e:
            print(f"{PROG} replay --ros: {e}", file=sys.stderr)
            return EXIT_SAFETY
        extra = {"ros": record["ros"]}
    else:
        record, _, track = run_episode(preset, stored["seed"], stored["index"])
        if args.plot:
            from .report import episode_paths
            episode_paths(track, record, Path(args.plot))
        extra = {}
    print(json.dumps({"replayed": {k: record.get(k) for k in OUTCOME_KEYS},
                      "stored": {k: stored.get(k) for k in OUTCOME_KEYS},
                      "same_outcome": all(record[k] == stored[k] for k in SAME_OUTCOME_KEYS),
                      "mode": "ros" if args.ros else "lockstep", **extra}))
    return EXIT_SAFETY if record["collision"] or record["crashed"] else EXIT_OK


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point; returns the exit status (see the module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] == "replay":
            return replay(_parse(_replay_parser, argv[1:]))
        return run(_parse(_parser, argv))
    except (_ArgError, InputError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
