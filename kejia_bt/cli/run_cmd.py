"""``kejia run TREE``: run a tree file in a world, showing its status live."""

from __future__ import annotations

import inspect
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from kejia_bt.bt.plan_node import PlanNode
from kejia_bt.cli.common import add_ground_timeout, grounding_limits, picture
from kejia_bt.cli.episode_opts import Outputs
from kejia_bt.cli.episode_opts import add_options as add_episode_options
from kejia_bt.cli.live_view import LiveScreen, PlainLog, is_terminal
from kejia_bt.errors import KejiaError
from kejia_bt.events import Dialogue
from kejia_bt.executive import Executive, merge
from kejia_bt.inputs import number, output_file, whole_number
from kejia_bt.planning.plan import Constraint
from kejia_bt.planning.planner import Planner
from kejia_bt.trees import load_tree
from kejia_bt.world import World
from kejia_bt.worlds.registry import WorldKind, world_kind, world_kinds
from kejia_bt.worlds.scenario import MAX_TICKS_PER_ACTION
from kejia_bt.worlds.symbolic import SymbolicWorld

if TYPE_CHECKING:
    from kejia_bt.nlu import Command


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="run a tree file (trees/*.xml) in a world")
    p.add_argument("tree")
    p.add_argument("--world", default="symbolic", metavar="KIND",
                   help=f"the world to run in: {', '.join(world_kinds())} (default %(default)s)")
    p.add_argument("--scenario", metavar="FILE", help="people and failures to script (TOML)")
    p.add_argument("--seed", type=whole_number(0, 2**31 - 1), default=0, metavar="N",
                   help="the episode's randomisation seed (sapien: the kitchen's layout, oven pose, colours, "
                        "lights, camera mounts, sensor noise), 0 to 2^31-1 (default %(default)s)")
    p.add_argument("--log", metavar="FILE.jsonl", type=output_file(),
                   help="write the episode record: every tick and event as JSON lines (kejia view, kejia replay)")
    p.add_argument("--say", metavar="SENTENCE", help="an English command: its goals, constraints and facts apply")
    p.add_argument("--listen", metavar="FILE.wav", help="a spoken command (recognised offline), then as --say")
    p.add_argument("--yes", action="store_true", help="do not echo the understood command before running")
    p.add_argument("--max-replans", type=whole_number(0, 1000), default=10, help="replans allowed in the run, 0 to 1,000")
    p.add_argument("--time-limit", type=number(0.0, 1e7, low_open=True), default=None, metavar="S", help="seconds of world time")
    p.add_argument("--ticks-per-action", type=whole_number(1, MAX_TICKS_PER_ACTION), default=3,
                   help=f"symbolic world: ticks an action takes, 1 to {MAX_TICKS_PER_ACTION:,}")
    p.add_argument("--rate", type=number(0.1, 1e9, "a rate in Hz"), default=None, metavar="HZ", help="pace ticks in real time (default: 20 Hz on a terminal, unpaced otherwise)")
    p.add_argument("--render", metavar="FILE.svg", type=picture(), help="draw the tree as it stood at the end (SVG/PNG/dot)")
    p.add_argument("--record", metavar="FILE.mp4", type=output_file(".mp4"), help="a video, in a world kind with a recorder (sapien: the overview, head and gripper cameras)")
    p.add_argument("--strict", action="store_true")
    add_episode_options(p)
    add_ground_timeout(p)
    p.set_defaults(func=run)


def _plan_nodes(root) -> list[PlanNode]:
    return [n for n in root.iterate() if isinstance(n, PlanNode)]


def _kind(name: str) -> WorldKind:
    try:
        return world_kind(name)
    except KejiaError as exc:
        raise KejiaError(f"--world {name}: {exc}") from None


def make_world(kind: str | WorldKind, root, scenario_path: str | None, ticks_per_action: int, seed: int = 0) -> World:
    """A world of ``kind`` for the domain of the tree's first ``<Plan>`` node, on ``seed``."""
    if isinstance(kind, str):
        kind = _kind(kind)
    nodes = _plan_nodes(root)
    if not nodes:
        raise KejiaError("the tree has no <Plan> node: the world needs a domain")
    extra = {"seed": seed} if _takes(kind.make, "seed") else {}
    if seed and not extra:
        raise KejiaError(f"--seed {seed}: the {kind.name} world takes no seed (its make() has no 'seed' argument)")
    return kind.make(nodes[0].domain, nodes[0].instance, scenario=scenario_path, ticks_per_action=ticks_per_action,
                     **extra)


def _takes(function, name: str) -> bool:
    """Whether ``function`` accepts the keyword ``name`` (plugins written before ``--seed`` do not)."""
    try:
        parameters = inspect.signature(function).parameters
    except (TypeError, ValueError):
        return True
    return name in parameters or any(p.kind is p.VAR_KEYWORD for p in parameters.values())


def _hear(args, root) -> tuple[str, list[tuple[str, str]]]:
    """The sentence of ``--say``, or the one ``--listen`` recognised, and the question asked
    about it with its answer (on a terminal only: 'Did you say "..."?'; elsewhere an unsure
    recognition is refused)."""
    nodes = _plan_nodes(root)
    if not nodes:
        raise KejiaError(f"{args.tree}: --say/--listen need a <Plan> node whose domain the command is about")
    domain, instance = nodes[0].domain, nodes[0].instance
    sentence = args.say
    asked: list[tuple[str, str]] = []
    if args.listen:
        from kejia_bt.nlu.speech import SpeechError, heard, recognition

        found = recognition(args.listen, domain, instance)
        sentence = heard(found, args.listen, domain)
        if found.unsure:
            question = f'Did you say "{sentence}"? (yes/no)'
            if not _interactive():
                raise SpeechError(f"{args.listen}: not sure what I heard (perhaps \"{sentence}\"): "
                                  "say it again, or run on a terminal to confirm it")
            answer = _ask(question).strip().lower()
            asked.append((question, answer))
            if answer not in ("y", "yes"):
                raise SpeechError(f"{args.listen}: not understood (not \"{sentence}\", you said)")
        print(f"heard: {sentence}", file=sys.stderr)
    return sentence, asked


def _understand(args, root, said: tuple[str, list[tuple[str, str]]] | None = None,
                **seen) -> tuple[Command, list[tuple[str, str]]]:
    """The command of ``--say`` or ``--listen`` (``said``: :func:`_hear`'s, heard already),
    understood against the tree's first plan node, and the questions asked back about it with
    their answers (on a terminal only: "Which cup: the red one on the table or the blue one on
    the counter?"; elsewhere it is refused as is). ``seen``: what the world perceives, for a
    world kind that reports what things look like (:func:`_perceived`: ``attributes`` and
    ``state``, :func:`kejia_bt.nlu.parse_command`'s); without it the descriptions and the
    questions are read in the instance's initial state, the symbolic world's own."""
    from kejia_bt.nlu.dialogue import understand

    sentence, asked = said if said is not None else _hear(args, root)
    node = _plan_nodes(root)[0]
    command, turns = understand(sentence, node.domain, node.instance, ask=_ask if _interactive() else None, **seen)
    turns = [*asked, *turns]
    if not args.yes:
        print(f"understood: {command.paraphrase}", file=sys.stderr)
    return command, turns


def _check_words(sentence: str, root) -> None:
    """Refuse now, before a world that perceives is made (seconds of simulator start-up), what
    no percept can change: an unknown word (unless a terminal will be asked "Did you mean ...?"
    once the world is there) or a sentence outside the grammar. A description that fits no thing
    or several waits for the world: what it sees may settle it ("the red cup")."""
    from kejia_bt.nlu import NLUError, NotUnderstoodError, UnknownWordError, parse_command

    node = _plan_nodes(root)[0]
    try:
        parse_command(sentence, node.domain, node.instance)
    except UnknownWordError as exc:
        if not (exc.known and _interactive()):
            raise
    except NotUnderstoodError:
        raise
    except NLUError:
        pass


def _perceived(kind: WorldKind, world: World, planner: Planner) -> dict:
    """What ``world`` perceives after its first look, as the dialogue layer reads descriptions
    with and words its questions back in: what the things look like (``attributes``:
    ``colour(cup,red)``, in place of the instance's facts of the same name) and where they are
    (``state``: the percept's ``on(cup,counter)``, ``in(cup,oven)``, merged into the instance's
    initial state as the executive's first belief is: observable fluents from the percept, the
    rest from the instance). "Which cup: the blue one on the counter or ...?" then names the
    places seen, and "the one on the counter" picks the cup seen there."""
    assert kind.attributes is not None  # (a kind that perceives)
    attributes = list(kind.attributes(world))  # (the sapien kind looks here)
    return {"attributes": attributes, "state": merge(planner.initial, world.perceive(), planner.observable)}


def _planner(args, root) -> tuple[tuple[str, str | None], Planner]:
    """The planner of the tree's first plan node, under the executive's key for it (built once:
    the perceived state, the told facts and the executive share it)."""
    node = _plan_nodes(root)[0]
    key = (str(Path(node.domain)), str(Path(node.instance)) if node.instance else None)
    return key, Planner(node.domain, node.instance, strict=args.strict)


def _noted(args, planner: Planner, command: Command) -> None:
    """Echo what the command's facts change in the state the executive starts from: what a fact
    excludes is removed by the domain's own state constraints, a contradiction is bad input."""
    removed, added = command.changes(planner.initial, planner)
    if not args.yes:
        print(f"noted: {' '.join([*(f'-{f}' for f in removed), *(f'+{f}' for f in added)])}", file=sys.stderr)


def _interactive() -> bool:
    """Someone at a terminal who can answer a question back."""
    return is_terminal(sys.stdin) and is_terminal(sys.stderr)


def _ask(question: str) -> str:
    print(f"kejia: {question} ", end="", file=sys.stderr, flush=True)
    return sys.stdin.readline()


def run(args) -> int:
    with grounding_limits(args):
        return _run(args)


def _run(args) -> int:
    kind = _kind(args.world)
    root = load_tree(args.tree)
    if not _plan_nodes(root):
        raise KejiaError(f"{args.tree}:1: the tree has no <Plan> node: the world needs a domain "
                         "(kejia render draws the tree)")
    command = None
    turns: list[tuple[str, str]] = []
    said = None
    if args.say or args.listen:
        if args.say and args.listen:
            raise KejiaError("give --say or --listen, not both")
        if kind.attributes is None:
            command, turns = _understand(args, root)
        else:
            # the command is read with what the world sees ("the red cup"): the world first, but
            # what no percept changes is refused before it is made
            said = _hear(args, root)
            _check_words(said[0], root)
    if args.record and kind.recorder is None:
        others = [name for name in world_kinds() if name != kind.name]
        suggestion = f"--world {' or '.join(others)}" if others else "a world kind with a recorder"
        raise KejiaError(f"--record needs {suggestion} (the {kind.name} world has no recorder)")
    if args.record and Path(args.record).suffix.lower() != ".mp4":
        raise KejiaError(f"--record {args.record}: give a .mp4 file")
    planners = {}
    if command is not None and command.facts:
        key, planner = _planner(args, root)
        _noted(args, planner, command)
        planners = {key: planner}
    world = make_world(kind, root, args.scenario, args.ticks_per_action, args.seed)
    try:
        if said is not None:
            key, planner = _planner(args, root)
            planners = {key: planner}
            command, turns = _understand(args, root, said, **_perceived(kind, world, planner))
            if command.facts:
                _noted(args, planner, command)
        goals: tuple[str, ...] = tuple(command.goals) if command is not None else ()
        constraints: tuple[Constraint, ...] = tuple(command.constraints) if command is not None else ()
        facts: tuple[str, ...] = tuple(command.facts) if command is not None else ()
        if facts and isinstance(world, SymbolicWorld):
            # the symbolic world is what it is said to be: a told fact holds in it
            world.state = command.apply(world.state, world.planner)
        inner = world
        outputs = Outputs(args, kind, world, goals=goals, constraints=constraints, facts=facts)
    except BaseException:
        world.close()  # a command refused against what the world sees leaves no simulator running
        for planner in planners.values():
            planner.close()
        raise
    if outputs.recorder is not None:  # every percept read and skill step goes into the episode record
        world = outputs.recorder.wrap(world)
    executive = Executive(world, max_replans=args.max_replans, time_limit=args.time_limit,
                          extra_goals=goals, extra_constraints=constraints, facts=facts, strict=args.strict,
                          planners=planners)
    live = is_terminal(sys.stdout)
    rate = args.rate if args.rate is not None else (20.0 if live or args.view else None)
    screen = LiveScreen(sys.stdout, args.tree) if live else None
    log = outputs.recorder
    outputs.attach(root, executive)
    if screen:
        executive.listeners.append(screen)
    else:
        executive.listeners.append(PlainLog(sys.stdout))
    if log:
        executive.listeners.append(log.event)
    for question, answer in turns:  # the questions asked back, in the run's log
        executive.emit(Dialogue(tick=0, time=0.0, question=question, answer=answer))
    if hasattr(world, "listeners"):
        world.listeners.extend(executive.listeners)
    recorder = None
    if args.record and kind.recorder is not None:
        recorder = kind.recorder(inner, args.record)
        executive.listeners.append(recorder.event)

    def on_tick(tree) -> None:
        outputs.tick(tree, world)
        if recorder:
            recorder.tick()
        if screen:
            screen.draw(tree, world)
        if rate:
            time.sleep(1.0 / rate)

    try:
        result = executive.run(root, on_tick=on_tick)
    except Exception:
        # bad input met mid-run (or a bug): no half-written log is left
        outputs.discard()
        log = None
        raise
    finally:
        if log:
            outputs.close()
        if recorder:
            print(f"wrote {recorder.close()} ({recorder.frames} frames)", file=sys.stderr)
        world.close()
    if args.render:
        from kejia_bt.cli.render_cmd import write_picture

        print(f"wrote {write_picture(root, Path(args.render))}", file=sys.stderr)
    if screen:
        print(f"\n{result.outcome.value}: {result.reason} ({result.ticks} ticks, {result.replans} replans)")
    if outputs.server is not None and live:
        print(f"the viewer stays at {outputs.server.url}: Ctrl-C to stop it", file=sys.stderr)
        try:
            outputs.server.wait()
        except KeyboardInterrupt:
            pass
    outputs.close_viewers()
    return 0 if result.ok else 1
